// The batch step: E sector instances advanced one decision interval. Every stage has a scalar
// reference and an xsimd variant with the same signature, both instantiated from one template
// body in the stage's own file (kinematics, spawn_exit, separation, observe, reward); step.cpp
// runs the stages of one block of instances back to back and splits blocks over OpenMP threads.
// Nothing here allocates: a step's scratch is the batch's (core::reserve_scratch, sized at allocation).
#pragma once
#include <cstdint>

#include "core/batch.hpp"
#include "core/sector.hpp"
#include "kernels/events.hpp"

namespace airlane::kernels {

enum class Impl { kScalar, kSimd };

// instances [e0, e1) of one block; e0, e1 multiples of core::kEnvAlign
struct Block {
  int e0, e1;
};

inline constexpr int kBlockEnvs = core::kStepBlockEnvs;

// actions: (n_slot x n_env_pad), 0 = min cruise CAS, 1 = hold, 2 = max cruise CAS
void begin_step_scalar(core::BatchState& b, const core::Sector& sec, const int32_t* actions, Block blk);
void begin_step_simd(core::BatchState& b, const core::Sector& sec, const int32_t* actions, Block blk);
// one physics sub-step: speed toward the command at the acceleration limit, along the route
void kinematics_scalar(core::BatchState& b, const core::Sector& sec, Block blk);
void kinematics_simd(core::BatchState& b, const core::Sector& sec, Block blk);
// exits at the route's end, then due spawns
void spawn_exit_scalar(core::BatchState& b, const core::Sector& sec, Block blk);
void spawn_exit_simd(core::BatchState& b, const core::Sector& sec, Block blk);
// pairs of the block (indices into sector.los_pairs, ascending) close enough at the start of the
// step to lose separation within it (a distance bound, so exact); returns how many were written.
// grid: scratch for the neighbour grid (BatchState::StepScratch::grid), used if sector.neighbour_grid
int near_pairs_scalar(const core::BatchState& b, const core::Sector& sec, Block blk, int32_t* pairs, int32_t* grid);
int near_pairs_simd(const core::BatchState& b, const core::Sector& sec, Block blk, int32_t* pairs, int32_t* grid);
// the pairs a block checks during one step; capacity 3 x sector.los_pairs (near pairs, plus the
// pairs of every slot an aircraft enters during the step, each slot added once)
struct PairList {
  int32_t* pairs;
  uint8_t* slot_added;  // (n_slot)
  int n;
  int capacity;  // of pairs (checked by AIRLANE_ASSERT in debug and sanitizer builds)
};
// loss of separation over the listed pairs (nullptr: every pair that can meet); removals when
// on_conflict = remove
void separation_scalar(core::BatchState& b, const core::Sector& sec, Block blk, PairList* list);
void separation_simd(core::BatchState& b, const core::Sector& sec, Block blk, PairList* list);
// end of step: own features, N closest allowed neighbours, observations, closest distances
// (grid: as near_pairs'). in_step: called at the end of step(), after begin_step set `acted`; lane
// groups with no aircraft now nor at the last observation keep their rows (zeros) unwritten
void observe_scalar(core::BatchState& b, const core::Sector& sec, Block blk, int32_t* grid, bool in_step);
void observe_simd(core::BatchState& b, const core::Sector& sec, Block blk, int32_t* grid, bool in_step);
// end of step, after observe: the reward of every aircraft that acted and stayed
void reward_scalar(core::BatchState& b, const core::Sector& sec, Block blk);
void reward_simd(core::BatchState& b, const core::Sector& sec, Block blk);
// episode end and in-place reset of finished instances (scalar: per-instance bookkeeping)
void finish_episodes(core::BatchState& b, const core::Sector& sec, Block blk);

// the whole step for all instances; threads <= 0 uses OpenMP's default
void step(core::BatchState& b, const core::Sector& sec, const int32_t* actions, Impl impl, int threads = 0);
// seconds in each stage of the step, summed over blocks and threads (airlane bench's
// step_stage_seconds; the clock calls cost a few per cent, so the step itself runs without them)
struct StageSeconds {
  double begin_step = 0, near_pairs = 0, kinematics = 0, spawn_exit = 0, separation = 0, finish = 0, observe = 0,
         reward = 0;
  void add(const StageSeconds& o) {
    begin_step += o.begin_step, near_pairs += o.near_pairs, kinematics += o.kinematics, spawn_exit += o.spawn_exit;
    separation += o.separation, finish += o.finish, observe += o.observe, reward += o.reward;
  }
};
// step() with every block's stages timed, added into `out`
void step_timed(core::BatchState& b, const core::Sector& sec, const int32_t* actions, Impl impl, int threads,
                StageSeconds& out);
// observations for the current state without stepping (after init_batch)
void observe_all(core::BatchState& b, const core::Sector& sec, Impl impl);

}  // namespace airlane::kernels
