// Rollouts: all E sector instances stepped T decision steps with sampled actions. Every aircraft
// is its own trajectory: it starts when it first acts and ends (terminal) when it departs; a slot
// that a new aircraft takes over starts a new chain, so no return ever crosses aircraft, and the
// episode auto-reset only ever follows terminal transitions. A chain cut by the horizon is
// bootstrapped from the critic's value of its next observation.
#pragma once
#include <vector>

#include "core/batch.hpp"
#include "kernels/runner.hpp"
#include "train/policy.hpp"

namespace airlane::train {

struct Rollout {
  int n_in = 0;
  std::size_t n = 0;               // transitions stored, in time order
  std::vector<float> obs;          // (n x n_in) row-major
  std::vector<int32_t> action, next, lane;
  std::vector<int32_t> shard;      // the learner's shard of the instance it came from
  std::vector<uint64_t> aircraft;  // (instance, episode, aircraft id): who acted, for checks
  std::vector<uint8_t> terminal;
  std::vector<float> logp, value, reward, boot, adv, ret;
  void reserve(std::size_t cap, int inputs);
  void clear() { n = 0; }
};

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
  core::BatchState& env() { return env_; }
  const core::Sector& sector() const { return sec_; }
  std::vector<int32_t>& last() { return last_; }
  uint64_t seed() const { return seed_; }
  double agent_steps = 0;  // total so far

 private:
  const core::Sector& sec_;
  core::BatchState env_;
  uint64_t seed_;
  kernels::Impl impl_;
  std::vector<int32_t> shard_;  // per local instance
  std::vector<int32_t> last_;  // per lane: the transition of the aircraft acting there (-1: none)
  core::AlignedVec<int32_t> actions_;
  ActBatch ab_;
};

}  // namespace airlane::train
