// The step's orchestration: all stages of one block of instances back to back (the block stays
// in cache), blocks split over OpenMP threads. The stages live one per file beside this one.
#include "kernels/step.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <mutex>
#include <utility>
#include <vector>

#include "kernels/block.hpp"

namespace airlane::kernels {

namespace {

using core::BatchState;
using core::Sector;

// what a block's stages cost: NoClock in the step itself, StageClock in step_timed
struct NoClock {
  void lap(double StageSeconds::*) {}
};
struct StageClock {
  StageSeconds acc;
  std::chrono::steady_clock::time_point t = std::chrono::steady_clock::now();
  void lap(double StageSeconds::*stage) {
    auto now = std::chrono::steady_clock::now();
    acc.*stage += std::chrono::duration<double>(now - t).count();
    t = now;
  }
};

template <class T, class Clock>
void run_block(BatchState& b, const Sector& sec, const int32_t* actions, Block blk, int thread, Clock& clk) {
  BatchState::StepScratch& scratch = b.scratch[std::size_t(thread)];  // this thread's, sized by reserve_scratch
  Stages<T>::begin_step(b, sec, actions, blk);
  clk.lap(&StageSeconds::begin_step);
  PairList list{scratch.pairs.data(), scratch.slot_added.data(), 0, int(scratch.pairs.size())};
  if (sec.prune_pairs) {
    list.n = Stages<T>::near_pairs(b, sec, blk, list.pairs, scratch.grid.data());
    std::fill(scratch.slot_added.begin(), scratch.slot_added.end(), 0);
  }
  clk.lap(&StageSeconds::near_pairs);
  for (int sub = 0; sub < sec.n_sub; ++sub) {
    Stages<T>::kinematics(b, sec, blk);
    clk.lap(&StageSeconds::kinematics);
    Stages<T>::spawn_exit(b, sec, blk);
    clk.lap(&StageSeconds::spawn_exit);
    Stages<T>::separation(b, sec, blk, sec.prune_pairs ? &list : nullptr);
    clk.lap(&StageSeconds::separation);
  }
  finish_episodes(b, sec, blk);
  clk.lap(&StageSeconds::finish);
  Stages<T>::observe(b, sec, blk, scratch.grid.data(), true);
  clk.lap(&StageSeconds::observe);
  Stages<T>::reward(b, sec, blk);
  clk.lap(&StageSeconds::reward);
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// returns the wall time and the share of the team's thread-time not spent in blocks: waking late
// and waiting at the join, which another process on a core makes large (core::ThreadTuner)
template <class F>
std::pair<double, double> for_blocks(const BatchState& b, int threads, F&& f) {
  const int live = core::live_envs(b.n_env);  // the padding past it is never stepped
  const int n_block = (live + kBlockEnvs - 1) / kBlockEnvs;
  const int n_threads = threads > 0 ? threads : omp_get_max_threads();
  const auto t0 = std::chrono::steady_clock::now();
  double working = 0;
  int team = 1;
  // dynamic: a thread whose core another process shares takes fewer blocks (issue 31); a block's
  // result does not depend on the thread that steps it
#pragma omp parallel num_threads(n_threads) reduction(+ : working)
  {
    const auto in = std::chrono::steady_clock::now();
#pragma omp for schedule(dynamic, 1) nowait
    for (int k = 0; k < n_block; ++k) {
      f(Block{k * kBlockEnvs, std::min(live, (k + 1) * kBlockEnvs)}, omp_get_thread_num());
    }
    working += seconds_since(in);
    if (omp_get_thread_num() == 0) team = omp_get_num_threads();
  }
  const double wall = seconds_since(t0);
  return {wall, wall > 0 ? std::max(0.0, 1.0 - working / (team * wall)) : 0.0};
}

}  // namespace

void step(BatchState& b, const Sector& sec, const int32_t* actions, Impl impl, int threads) {
  const int max = threads > 0 ? threads : omp_get_max_threads();
  reserve_scratch(b, sec, max);  // allocates only past the machine's threads
  const int run = b.step_threads.next(max);
  const auto [wall, idle] = for_blocks(b, run, [&](Block blk, int thread) {
    NoClock clk;
    if (impl == Impl::kSimd)
      run_block<VF>(b, sec, actions, blk, thread, clk);
    else
      run_block<float>(b, sec, actions, blk, thread, clk);
  });
  b.step_threads.record(wall, idle);
}

void step_timed(BatchState& b, const Sector& sec, const int32_t* actions, Impl impl, int threads, StageSeconds& out) {
  std::mutex m;
  reserve_scratch(b, sec, threads > 0 ? threads : omp_get_max_threads());
  for_blocks(b, threads, [&](Block blk, int thread) {
    StageClock clk;
    if (impl == Impl::kSimd)
      run_block<VF>(b, sec, actions, blk, thread, clk);
    else
      run_block<float>(b, sec, actions, blk, thread, clk);
    std::lock_guard<std::mutex> lock(m);
    out.add(clk.acc);
  });
}

void observe_all(BatchState& b, const Sector& sec, Impl impl) {
  const int threads = omp_get_max_threads();
  reserve_scratch(b, sec, threads);
  for_blocks(b, threads, [&](Block blk, int thread) {
    int32_t* grid = b.scratch[std::size_t(thread)].grid.data();
    if (impl == Impl::kSimd)
      observe_simd(b, sec, blk, grid, false);
    else
      observe_scalar(b, sec, blk, grid, false);
  });
}

}  // namespace airlane::kernels
