// Google Benchmark: each kernel and the whole step, scalar vs SIMD, on case1 with 4096 instances
// and random actions, after a warm-up that fills the sectors. Items = agent-steps (for the
// per-kernel benchmarks: aircraft-slots advanced one sub-step, or observed once).
#include <benchmark/benchmark.h>
#include <omp.h>

#include "core/scenario.hpp"
#include "kernels/control.hpp"
#include "kernels/step.hpp"

using namespace airlane;

namespace {

struct World {
  core::Sector sec;
  core::BatchState b;
  core::AlignedVec<int32_t> actions;
  World(int envs) {
    sec = core::build_sector(core::load_scenario("case1"));
    kernels::init_batch(b, sec, envs, 1);
    actions.assign(b.n_lanes(), 1);
    for (int t = 0; t < 300; ++t) next();
  }
  void next() {
    kernels::random_actions(b, sec, actions.data());
    kernels::step(b, sec, actions.data(), kernels::Impl::kSimd, 0);
  }
  double active() const {
    double n = 0;
    for (std::size_t i = 0; i < b.n_lanes(); ++i) n += b.active[i];
    return n;
  }
};

World& world() {
  static World w(4096);
  return w;
}

void BM_Step(benchmark::State& st, kernels::Impl impl) {
  World& w = world();
  int threads = int(st.range(0));
  double agents = 0;
  for (auto _ : st) {
    st.PauseTiming();
    kernels::random_actions(w.b, w.sec, w.actions.data());
    st.ResumeTiming();
    kernels::step(w.b, w.sec, w.actions.data(), impl, threads);
    st.PauseTiming();
    for (std::size_t i = 0; i < w.b.n_lanes(); ++i) agents += w.b.acted[i];
    st.ResumeTiming();
  }
  st.SetItemsProcessed(int64_t(agents));
}

// one kernel over all blocks on one thread
template <class K>
void BM_Kernel(benchmark::State& st, K kernel) {
  World& w = world();
  double active = w.active();
  for (auto _ : st) {
    const int live = core::live_envs(w.b.n_env);  // the lanes the step runs over
    for (int e0 = 0; e0 < live; e0 += kernels::kBlockEnvs) {
      kernel(w.b, w.sec, kernels::Block{e0, std::min(live, e0 + kernels::kBlockEnvs)});
    }
  }
  st.SetItemsProcessed(int64_t(active) * int64_t(st.iterations()));
}

}  // namespace

BENCHMARK_CAPTURE(BM_Step, scalar, kernels::Impl::kScalar)
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Step, simd, kernels::Impl::kSimd)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
// one kernel over every block of the 4096 instances, on one thread (kinematics keeps moving the world on)
BENCHMARK_CAPTURE(BM_Kernel, kinematics_scalar, kernels::kinematics_scalar)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Kernel, kinematics_simd, kernels::kinematics_simd)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Kernel, separation_scalar, [](auto& b, auto& s, auto blk) {
  kernels::separation_scalar(b, s, blk, nullptr);
}) -> Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Kernel, separation_simd, [](auto& b, auto& s, auto blk) {
  kernels::separation_simd(b, s, blk, nullptr);
}) -> Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Kernel, observe_scalar, [](auto& b, auto& s, auto blk) {
  kernels::observe_scalar(b, s, blk, b.scratch[0].grid.data(), true);
}) -> Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Kernel, observe_simd, [](auto& b, auto& s, auto blk) {
  kernels::observe_simd(b, s, blk, b.scratch[0].grid.data(), true);
}) -> Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
