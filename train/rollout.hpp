// Rollouts: all E sector instances stepped T decision steps with sampled actions. Every aircraft
// is its own trajectory: it starts when it first acts and ends (terminal) when it departs; a slot
// that a new aircraft takes over starts a new chain, so no return ever crosses aircraft, and the
// episode auto-reset only ever follows terminal transitions. A chain cut by the horizon is
// bootstrapped from the critic's value of its next observation.
#pragma once
#include <optional>
#include <vector>

#include "core/batch.hpp"
#include "kernels/runner.hpp"
#include "train/policy.hpp"

namespace airlane::train {

// every per-transition array once: type, name, values per transition (w = n_in for the observation)
#define AIRLANE_ROLLOUT_FIELDS(X)                                                              \
  X(float, obs, w)         /* (n x n_in) row-major */                                          \
  X(int32_t, action, 1)    /* kernels::Action */                                               \
  X(int32_t, next, 1)      /* the same aircraft's next transition, -1: none in this rollout */ \
  X(int32_t, lane, 1)      /* slot x instance lane it acted in */                              \
  X(int32_t, shard, 1)     /* the learner's shard of the instance it came from */              \
  X(uint64_t, aircraft, 1) /* (instance, episode, aircraft id): who acted, for checks */       \
  X(uint8_t, terminal, 1)  /* the aircraft departed after it */                                \
  X(float, logp, 1) X(float, value, 1) X(float, reward, 1) X(float, boot, 1) X(float, adv, 1) X(float, ret, 1)

struct Rollout {
  int n_in = 0;
  std::size_t n = 0;  // transitions stored, in time order
#define AIRLANE_ROLLOUT_DECLARE(type, name, w) std::vector<type> name;
  AIRLANE_ROLLOUT_FIELDS(AIRLANE_ROLLOUT_DECLARE)
#undef AIRLANE_ROLLOUT_DECLARE
  std::size_t capacity() const { return action.size(); }
  void reserve(std::size_t cap, int inputs);  // room for cap transitions (the stored ones kept)
  void clear() { n = 0; }
};
// appends src's transitions to dst (growing it, doubling); chains stay within their own rollout
void append_rollout(Rollout& dst, const Rollout& src);

// episodes that finished during a rollout
struct FinishedEpisode {
  int env, episode;  // env: the instance's index in the run
  core::EpisodeMetrics m;
};

// where a Collector's instances sit in a run: instances [first, first + envs) of `total` (0: the
// collector's own envs), which the learner splits into `shards` contiguous blocks
// (block_lo(total, shards, s)); the instance's random-draw key is its index in the run
struct Placement {
  int first = 0, total = 0, shards = 1;
  int shard_of(int instance) const;  // the shard of a global instance index
};

class Collector {
 public:
  Collector(const core::Sector& sec, int envs, uint64_t seed, kernels::Impl impl = kernels::Impl::kSimd,
            Placement place = {});
  // T decision steps of every instance; appends to `ro` (cleared first) and `done`
  void collect(Policy& pol, int steps, Rollout& ro, std::vector<FinishedEpisode>& done);
  // fly behind `shield` from now on (TrainConfig::shield): the policy's action is stored, the
  // shield's flown, and an action it replaces costs `penalty` in that transition's reward
  void set_shield(kernels::Shield shield, float penalty);
  core::BatchState& env() { return env_; }
  const core::Sector& sector() const { return sec_; }
  std::vector<int32_t>& last() { return last_; }
  uint64_t seed() const { return seed_; }
  double agent_steps = 0;            // total so far
  int64_t shield_interventions = 0;  // actions the shield replaced, so far

 private:
  const core::Sector& sec_;
  core::BatchState env_;
  uint64_t seed_;
  kernels::Impl impl_;
  std::vector<int32_t> shard_;  // per local instance
  std::vector<int32_t> last_;   // per lane: the transition of the aircraft acting there (-1: none)
  core::AlignedVec<int32_t> actions_;
  ActBatch ab_;
  std::optional<kernels::Shield> shield_;
  float shield_penalty_ = 0;
  core::AlignedVec<int32_t> proposed_;  // the policy's actions where a shield flies (actions_: the shield's)
};

}  // namespace airlane::train
