// BatchState: E sector instances x M aircraft slots, struct-of-arrays, 64-byte aligned,
// allocated once. Slot fields are indexed slot * n_env_pad + env, so one SIMD lane is one
// sector instance and every load is contiguous.
//
// What a caller sees after step() (per slot s, env e, i = s * n_env_pad + e):
//   acted[i] = 1    the aircraft that held the slot when the step began flew actions[i];
//                   reward[i], closest[i], los_step[i] are its results for the step.
//   departed[i] = 1 that aircraft left during the step (exit, or removal on conflict): terminal,
//                   no next observation; dep_*[i] hold its final state.
//   fresh[i] = 1    a new aircraft entered the slot during the step (or at reset): obs holds
//                   its first observation; it has not acted yet.
//   active[i] = 1 and not fresh: the acting aircraft is still there and obs is its next observation.
// On the step an episode ends, episode_done[e] = 1, finished[e] holds its metrics, t_end_s[e]
// the time the step ended, and the sector has already reset in place: episode[e] is the new
// episode, its first aircraft are fresh, and departed records belong to episode[e] - 1.
#pragma once
#include <cstdint>
#include <limits>
#include <vector>

#include "core/aligned.hpp"
#include "core/metrics.hpp"
#include "core/sector.hpp"

namespace airlane::core {

inline constexpr int kEnvAlign = 16;  // widest SIMD lane count (AVX-512 floats)

// float fields per slot, (n_slot x n_env_pad); one list drives allocation, hashing and compare
#define AIRLANE_SLOT_FLOAT_FIELDS(X)                                                              \
  X(along)          /* distance flown along the route [nm] */                                     \
  X(tas)            /* true airspeed [kt] */                                                      \
  X(tas_cmd)        /* commanded TAS [kt] */                                                      \
  X(x)              /* position east [nm] */                                                      \
  X(y)              /* position north [nm] */                                                     \
  X(accel)          /* TAS change over the last sub-step [kt/s] */                                \
  X(active)         /* 1 = occupied */                                                            \
  X(conflicted)     /* 1 = this aircraft was ever in LOS */                                       \
  X(acted)          /* step output, see above */                                                  \
  X(departed)                                                                                     \
  X(fresh)                                                                                        \
  X(reward)                                                                                       \
  X(closest)        /* distance to the closest aircraft at the end of the step / departure [nm] */ \
  X(los_step)       /* 1 = the acting aircraft was in LOS at some sub-step of this step */        \
  X(pending_remove) /* on_conflict = remove: leaves at the end of this sub-step */                \
  X(t_spawn)        /* spawn time [s] */                                                          \
  X(tas_init)       /* initial TAS [kt], for the delay */                                         \
  X(dep_along)                                                                                    \
  X(dep_x)                                                                                        \
  X(dep_y)                                                                                        \
  X(dep_tas)                                                                                      \
  X(dep_conflicted)

#define AIRLANE_SLOT_INT_FIELDS(X) \
  X(ac_id)     /* id unique within the episode, in spawn order */ \
  X(dep_ac_id)

struct BatchState {
  int n_env = 0;      // sector instances in use
  int n_env_pad = 0;  // n_env rounded up to kEnvAlign; padding lanes never hold aircraft
  int n_slot = 0;
  int n_route = 0;
  int n_cp = 0;
  uint64_t seed = 0;

#define AIRLANE_DECLARE(name) AlignedVec<float> name;
  AIRLANE_SLOT_FLOAT_FIELDS(AIRLANE_DECLARE)
#undef AIRLANE_DECLARE
#define AIRLANE_DECLARE(name) AlignedVec<int32_t> name;
  AIRLANE_SLOT_INT_FIELDS(AIRLANE_DECLARE)
#undef AIRLANE_DECLARE

  // observations, feature-major: obs[f * n_slot * n_env_pad + i], f < sector.n_obs; this is a
  // column-major (n_slot * n_env_pad) x n_obs matrix. Zero for inactive slots.
  AlignedVec<float> obs;
  AlignedVec<float> nb_mask;  // (neighbours x n_slot x n_env_pad): 1 = neighbour k is real
  AlignedVec<float> feat;     // scratch: own features of every slot (6 x n_slot x n_env_pad)

  // per sector instance (n_env_pad)
  AlignedVec<float> sub_index;      // physics sub-steps elapsed in this episode
  AlignedVec<int32_t> episode;      // episode counter of this instance
  AlignedVec<int32_t> n_active;
  AlignedVec<int32_t> next_ac_id;   // = aircraft spawned so far this episode
  AlignedVec<uint8_t> episode_done; // step output
  AlignedVec<double> t_end_s;       // step output: time at the end of the step [s]
  std::vector<EpisodeMetrics> current, finished;
  AlignedVec<int32_t> los_cp_current, los_cp_finished;  // ((n_cp + 1) x n_env_pad), last = along route

  // arrivals per (route, env): next spawn as a sub-step index (+inf = none left), its exact time
  AlignedVec<float> next_spawn_sub;
  AlignedVec<double> next_spawn_t;
  AlignedVec<int32_t> route_spawned;

  // LOS pairs already counted this episode: ((n_slot x n_slot) x n_env_pad), i < j
  AlignedVec<uint8_t> pair_los;

  std::size_t slot_index(int s, int e) const { return std::size_t(s) * n_env_pad + e; }
  std::size_t n_lanes() const { return std::size_t(n_slot) * n_env_pad; }
  double time_s(const Sector& sec, int e) const { return double(sub_index[e]) * sec.scenario.substep_s; }
};

// allocates for n_env instances and resets every instance to episode 0 with `seed`
void init_batch(BatchState& b, const Sector& sec, int n_env, uint64_t seed);
// starts the next episode of instance e in place (episode counter must already be set)
void reset_env(BatchState& b, const Sector& sec, int e);
// every field, for checkpoints (restore into a batch made by init_batch with the same sector and
// n_env; throws std::runtime_error on a shape mismatch)
std::string serialize_batch(const BatchState& b);
void deserialize_batch(BatchState& b, const std::string& bytes);
// FNV-1a over every state field of the real instances (determinism tests)
uint64_t hash_state(const BatchState& b);
// first field that differs, "" when equal bitwise ("along[slot 3, env 17]: 1.5 vs 1.25")
std::string first_difference(const BatchState& a, const BatchState& b);

}  // namespace airlane::core
