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
#include <memory>
#include <string>
#include <vector>

#include "core/aligned.hpp"
#include "core/metrics.hpp"
#include "core/sector.hpp"
#include "core/threads.hpp"

namespace airlane::core {

inline constexpr int kEnvAlign = 16;       // widest SIMD lane count (AVX-512 floats)
inline constexpr int kStepBlockEnvs = 16;  // instances per block of the step (kernels::kBlockEnvs)

// instances rounded up to whole lane groups: the lanes the step runs over
inline int live_envs(int n_env) { return (n_env + kEnvAlign - 1) / kEnvAlign * kEnvAlign; }
// ... and the row length of every array: an odd number of 64-byte lines. A power-of-two row (4096
// instances: 16 KiB) puts one block's rows of every slot in the same few cache sets, which evict
// each other; case1 at 4096 instances stepped 1.9x slower for it (2.65 M against 4.93 M at 4112
// instances, one thread). The extra group of lanes is never stepped.
inline int padded_envs(int n_env) {
  int live = live_envs(n_env);
  return (live / kEnvAlign) % 2 == 0 ? live + kEnvAlign : live;
}

// Every array of the state, one list (type, name, rows, initial value): it drives allocation,
// checkpoint I/O, hashing and comparison. Each array is `rows` rows of n_env_pad lanes, element
// [row * n_env_pad + env]; per-slot arrays have row = slot (index slot * n_env_pad + env).
#define AIRLANE_SLOT_ARRAYS(X)                                                                           \
  X(float, along, n_slot, 0.0f)          /* distance flown along the route [nm] */                       \
  X(float, tas, n_slot, 0.0f)            /* true airspeed [kt] */                                        \
  X(float, tas_cmd, n_slot, 0.0f)        /* commanded TAS [kt] */                                        \
  X(float, x, n_slot, 0.0f)              /* position east [nm] */                                        \
  X(float, y, n_slot, 0.0f)              /* position north [nm] */                                       \
  X(float, accel, n_slot, 0.0f)          /* TAS change over the last sub-step [kt/s] */                  \
  X(float, active, n_slot, 0.0f)         /* 1 = occupied */                                              \
  X(float, conflicted, n_slot, 0.0f)     /* 1 = this aircraft was ever in LOS */                         \
  X(float, acted, n_slot, 0.0f)          /* step output, see above */                                    \
  X(float, departed, n_slot, 0.0f)       /* 1 = its aircraft left during the step (header) */            \
  X(float, fresh, n_slot, 0.0f)          /* 1 = a new aircraft entered the slot (header) */              \
  X(float, reward, n_slot, 0.0f)         /* the acting aircraft's reward for the step */                 \
  X(float, closest, n_slot, kInfF)       /* distance to the closest aircraft, end of step / departure */ \
  X(float, closest_nb, n_slot, kInfF)    /* scratch: to the closest filtered neighbour, end of step */   \
  X(float, los_step, n_slot, 0.0f)       /* 1 = the acting aircraft was in LOS at some sub-step */       \
  X(float, pending_remove, n_slot, 0.0f) /* on_conflict = remove: leaves at the end of this sub-step */  \
  X(float, t_spawn, n_slot, 0.0f)        /* spawn time [s] */                                            \
  X(float, tas_init, n_slot, 0.0f)       /* initial TAS [kt], for the delay */                           \
  X(float, dep_along, n_slot, 0.0f)      /* the departed aircraft's final state: along [nm], */          \
  X(float, dep_x, n_slot, 0.0f)          /* x, y [nm], */                                                \
  X(float, dep_y, n_slot, 0.0f)                                                                          \
  X(float, dep_tas, n_slot, 0.0f)        /* TAS [kt], */                                                 \
  X(float, dep_conflicted, n_slot, 0.0f) /* ever in LOS (1), */                                          \
  X(int32_t, ac_id, n_slot, 0)           /* id unique within the episode, in spawn order */              \
  X(int32_t, dep_ac_id, n_slot, 0)       /* its id */                                                    \
  X(float, fuel_kg, n_slot, 0.0f)        /* fuel burnt so far this flight [kg] */                        \
  X(float, n_adv, n_slot, 0.0f)          /* advisories so far this flight (changes of the command) */    \
  X(float, dep_fuel, n_slot, 0.0f)       /* the departed aircraft's fuel [kg], advisories, delay [s] */  \
  X(float, dep_adv, n_slot, 0.0f)        /* advisories */                                                \
  X(float, dep_delay, n_slot, 0.0f)      /* flight time - nominal [s]; NaN when removed */               \
  AIRLANE_KIND_ARRAYS(X)

// a mixed fleet's per-slot type fields (Sector::kinds), set at spawn: empty (0 rows) unless the sector
// flies more than one kind, so a one-type sector runs on the kind's constants. n_kind_rows = n_slot
// when mixed
#define AIRLANE_KIND_ARRAYS(X)                                                                       \
  X(float, kind, n_kind_rows, 0.0f)      /* index into Sector::kinds */                              \
  X(float, k_tas_min, n_kind_rows, 0.0f) /* the type's minimum cruise TAS [kt] */                    \
  X(float, k_tas_max, n_kind_rows, 0.0f) /* maximum cruise TAS [kt] */                               \
  X(float, k_dv, n_kind_rows, 0.0f)      /* the most TAS changes in one sub-step [kt] */             \
  X(float, k_sep, n_kind_rows, 0.0f)     /* its class's separation minimum [nm] */                   \
  X(float, k_f_lo, n_kind_rows, 0.0f)    /* fuel fit (Kind::f_*): TAS range [kt], centre, 1/scale */ \
  X(float, k_f_hi, n_kind_rows, 0.0f)                                                                \
  X(float, k_f_center, n_kind_rows, 0.0f)                                                            \
  X(float, k_f_inv, n_kind_rows, 0.0f)                                                               \
  X(float, k_f_c0, n_kind_rows, 0.0f) /* coefficients [kg/s] */                                      \
  X(float, k_f_c1, n_kind_rows, 0.0f)                                                                \
  X(float, k_f_c2, n_kind_rows, 0.0f)                                                                \
  X(float, k_f_c3, n_kind_rows, 0.0f)                                                                \
  X(float, k_f_c4, n_kind_rows, 0.0f)

#define AIRLANE_BATCH_ARRAYS(X)                                                                              \
  AIRLANE_SLOT_ARRAYS(X)                                                                                     \
  /* observations, feature-major: obs[f * n_slot * n_env_pad + i] (a column-major (lanes x n_obs) matrix) */ \
  X(float, obs, n_obs* n_slot, 0.0f)                                                                         \
  X(float, nb_mask, n_nb* n_slot, 0.0f)    /* 1 = neighbour k is real */                                     \
  X(float, feat, kOwnFeat* n_slot, 0.0f)   /* scratch: own features of every slot */                         \
  X(float, sub_index, 1, 0.0f)             /* physics sub-steps elapsed in this episode */                   \
  X(int32_t, episode, 1, 0)                /* episode counter of this instance */                            \
  X(int32_t, n_active, 1, 0)               /* occupied slots now */                                          \
  X(int32_t, next_ac_id, 1, 0)             /* = aircraft spawned so far this episode */                      \
  X(uint8_t, episode_done, 1, 0)           /* step output */                                                 \
  X(double, t_end_s, 1, 0.0)               /* step output: time at the end of the step [s] */                \
  X(int32_t, los_cp_current, n_cp + 1, 0)  /* LOS pairs per conflict point, last = along route */            \
  X(int32_t, los_cp_finished, n_cp + 1, 0) /* the same of the episode that just ended */                     \
  X(float, next_spawn_sub, n_route, kInfF) /* next arrival as a sub-step index (+inf = none left) */         \
  X(double, next_spawn_t, n_route, 0.0)    /* its exact time [s] */                                          \
  X(int32_t, route_spawned, n_route, 0)    /* aircraft spawned on each route this episode */                 \
  X(uint8_t, pair_los, n_slot* n_slot, 0)  /* LOS pairs already counted this episode, i < j */               \
  AIRLANE_UNCERTAINTY_ARRAYS(X)

// the uncertain world's arrays: empty (0 rows) unless the scenario switches that part on, so a
// scenario without uncertainty keeps its state, hashes and checkpoints as they were.
// n_surv = n_slot with surveillance error, n_pilot = n_slot with pilot uncertainty, n_wind = 1
// with wind, n_unc = 1 with any part (else 0)
#define AIRLANE_UNCERTAINTY_ARRAYS(X)                                                              \
  X(float, rep_x, n_surv, 0.0f)       /* reported position east [nm] (what observers see) */       \
  X(float, rep_y, n_surv, 0.0f)       /* reported position north [nm] */                           \
  X(float, rep_along, n_surv, 0.0f)   /* reported distance along the route [nm] */                 \
  X(float, rep_tas, n_surv, 0.0f)     /* reported TAS [kt] */                                      \
  X(float, rep_seen, n_surv, 0.0f)    /* 1 = the report reached this observation (no dropout) */   \
  X(float, bias_along, n_surv, 0.0f)  /* held errors of the flight (uncertainty.bias) [nm] */      \
  X(float, bias_cross, n_surv, 0.0f)  /* [nm] */                                                   \
  X(float, bias_tas, n_surv, 0.0f)    /* [kt] */                                                   \
  X(float, adv_tas, n_pilot, 0.0f)    /* the advisory not yet applied, as TAS [kt] */              \
  X(float, adv_due, n_pilot, kInfF)   /* the sub-step index it takes effect at (+inf: none) */     \
  X(float, uncoop, n_pilot, 0.0f)     /* 1 = this aircraft follows no advisory */                  \
  X(float, wind_x, n_wind, 0.0f)      /* wind now, east component [kt] */                          \
  X(float, wind_y, n_wind, 0.0f)      /* north component [kt] */                                   \
  X(float, wind_next_x, n_wind, 0.0f) /* the wind after the change [kt] */                         \
  X(float, wind_next_y, n_wind, 0.0f)                                                              \
  X(float, wind_change_sub, n_wind, kInfF)     /* sub-step index of the change (+inf: none) */     \
  X(float, lvl_position_sigma_nm, n_unc, 0.0f) /* this episode's levels (drawn from the ranges) */ \
  X(float, lvl_speed_sigma_kt, n_unc, 0.0f)                                                        \
  X(float, lvl_dropout, n_unc, 0.0f)                                                               \
  X(float, lvl_ignore, n_unc, 0.0f)                                                                \
  X(float, lvl_uncooperative, n_unc, 0.0f)                                                         \
  X(float, lvl_wind_max_kt, n_unc, 0.0f)                                                           \
  AIRLANE_WATCH_ARRAYS(X)

// the safety watch (Sector::watch_nm > 0, airlane safety): every pair's closest approach within
// watch_nm, folded into per-episode tallies when either aircraft leaves. n_watch = 1 when on (else
// 0), n_watch_pairs = n_slot * n_slot; "cur" is the episode running, "fin" the one that just ended
#define AIRLANE_WATCH_ARRAYS(X)                                                                                     \
  X(float, pair_min_d2, n_watch_pairs, kInfF)        /* closest squared distance of pair i < j so far [nm^2] */     \
  X(float, pair_min_t, n_watch_pairs, 0.0f)          /* when it was [s] */                                          \
  X(int32_t, watch_hist_cur, kWatchBins* n_watch, 0) /* pairs by closest approach, bins of watch_nm / kWatchBins */ \
  X(int32_t, watch_hist_fin, kWatchBins* n_watch, 0)                                                                \
  X(int32_t, nmac_cur, n_watch, 0) /* pairs closer than Sector::nmac_nm */                                          \
  X(int32_t, nmac_fin, n_watch, 0)                                                                                  \
  X(double, flight_s_cur, n_watch, 0.0) /* flight time of the aircraft that left [s] */                             \
  X(double, flight_s_fin, n_watch, 0.0)                                                                             \
  X(float, worst_cur_d2, n_watch, kInfF) /* the episode's closest pair [nm^2], when, its ids */                     \
  X(float, worst_cur_t, n_watch, 0.0f)                                                                              \
  X(int32_t, worst_cur_a, n_watch, -1)                                                                              \
  X(int32_t, worst_cur_b, n_watch, -1)                                                                              \
  X(float, worst_fin_d2, n_watch, kInfF)                                                                            \
  X(float, worst_fin_t, n_watch, 0.0f)                                                                              \
  X(int32_t, worst_fin_a, n_watch, -1)                                                                              \
  X(int32_t, worst_fin_b, n_watch, -1)

inline constexpr float kInfF = std::numeric_limits<float>::infinity();
inline constexpr int kWatchBins = 50;  // the closest-approach histogram of the safety watch

// one pair of aircraft entering loss of separation (BatchState::los_log): the episode, the ids and
// routes of both aircraft (lower slot first), whether each follows no advisory
// (uncertainty.uncooperative) and the leg of its route each is on
struct LosEvent {
  int32_t episode, id_a, id_b, route_a, route_b;
  bool uncoop_a, uncoop_b;
  int32_t leg_a, leg_b;
};

struct BatchState {
  int n_env = 0;      // sector instances in use
  int n_env_pad = 0;  // padded_envs(n_env); padding lanes never hold aircraft
  int n_slot = 0;
  int n_route = 0;
  int n_cp = 0;
  int n_obs = 0;                                       // observation width
  int n_nb = 0;                                        // neighbours observed
  int n_surv = 0, n_pilot = 0, n_wind = 0, n_unc = 0;  // rows of the uncertainty arrays (above)
  int n_watch = 0, n_watch_pairs = 0;                  // rows of the safety watch's arrays
  int n_kind_rows = 0;                                 // rows of the mixed fleet's arrays
  static constexpr int kOwnFeat = Sector::kOwnFeatures;
  uint64_t seed = 0;
  // the global index of instance 0: random draws are keyed by first_env + e, so an instance does
  // the same wherever it runs (one batch, or a block of a larger one on another rank)
  int first_env = 0;

#define AIRLANE_DECLARE(type, name, rows, init) AlignedVec<type> name;
  AIRLANE_BATCH_ARRAYS(AIRLANE_DECLARE)
#undef AIRLANE_DECLARE
  // allocate_batch places every array in this one block, on huge pages: a block of instances reads
  // some 80 rows per slot, each in its own 4 KiB page otherwise (arrays under 2 MiB had no huge pages;
  // case1's step at 4096 instances, one thread, ran 4-24 % faster on a Zen 4). A copy of the state
  // owns copies of the arrays and merely shares this
  std::shared_ptr<unsigned char> arena;
  // per instance (n_env_pad): metrics of the episode running now, and of the one that just ended
  std::vector<EpisodeMetrics> current, finished;
  // a step's working memory per thread (pair pruning, kernels/step.cpp): not state (never hashed,
  // compared or saved); allocate_batch sizes it for the machine's threads, a step that runs more
  // grows it before its parallel region
  struct StepScratch {
    std::vector<int32_t> pairs;       // the pairs near enough to meet this decision, 3 ints each
    std::vector<uint8_t> slot_added;  // per slot
    std::vector<int32_t> grid;        // two neighbour grids per instance of a block (kernels/grid.hpp)
  };
  std::vector<StepScratch> scratch;
  // how many of the step's threads run (core/threads.hpp: fewer while another process holds a
  // core); not state, like scratch
  ThreadTuner step_threads;
  // optional (kernels::RunOptions::los_events): per instance, every pair entering LOS, in order; not
  // state (never hashed, compared or saved); empty = not recorded. Only the thread stepping
  // instance e appends to los_log[e].
  std::vector<std::vector<LosEvent>> los_log;

  std::size_t slot_index(int s, int e) const { return std::size_t(s) * n_env_pad + e; }
  std::size_t n_lanes() const { return std::size_t(n_slot) * n_env_pad; }
  uint32_t key(int e) const { return uint32_t(first_env + e); }  // instance e's random-draw key
  double time_s(const Sector& sec, int e) const { return double(sub_index[e]) * sec.scenario.substep_s; }
};

// a step's scratch for `threads` threads (grown, never shrunk)
void reserve_scratch(BatchState& b, const Sector& sec, int threads);
// allocates every array for n_env instances, zeroed to the list's initial values (no aircraft:
// kernels::init_batch then starts the episodes)
void allocate_batch(BatchState& b, const Sector& sec, int n_env, uint64_t seed, int first_env = 0);
// every array and metric, for checkpoints (restore into a batch allocated for the same sector and
// n_env; throws std::runtime_error on a shape mismatch)
std::string serialize_batch(const BatchState& b);
void deserialize_batch(BatchState& b, const std::string& bytes);
// copies instances [src_off, src_off + n) of src into [dst_off, dst_off + n) of dst, every array and
// metric (the same sector); how the instances of ranks are gathered into one batch and back
void copy_instances(const BatchState& src, int src_off, BatchState& dst, int dst_off, int n);
// FNV-1a over every array and metric of the real instances (never the padding)
uint64_t hash_state(const BatchState& b);
// first difference of instances [0, n) of a against [off, off + n) of b over every array and metric
// ("along[row 3, env 17]: 1.5 vs 1.25"), "" when equal bitwise; n < 0: all of a's instances
std::string first_difference(const BatchState& a, const BatchState& b, int n = -1, int off = 0);

}  // namespace airlane::core
