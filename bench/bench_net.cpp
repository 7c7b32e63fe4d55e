// Google Benchmark: one DnnlNet (the paper's network, and the default preset's: attention over 8
// neighbours, the timing observation) on one thread, as each learner or policy thread runs it, per
// chunk size and precision; items = samples. It is how the chunk size
// (kDnnlRows) was chosen: too few rows and the per-call costs dominate, too many and a chunk's
// activations leave L2.
#include <benchmark/benchmark.h>
#include <omp.h>

#include <cmath>
#include <vector>

#include "bench/rates.hpp"
#include "core/scenario.hpp"
#include "core/sector.hpp"
#include "train/config.hpp"
#include "train/dnnl_net.hpp"
#include "train/evaluate.hpp"
#include "train/sectors.hpp"

using namespace airlane;
using namespace airlane::train;

namespace {

using bench::kForwardFlop;
using bench::kUpdateFlop;

// the default preset's network on case1
NetShape default_shape() {
  const TrainConfig cfg = preset_config("default");
  return shape_for(core::build_sector(as_trained(core::load_scenario("case1"), cfg)), cfg);
}

struct Net {
  NetShape s;
  std::vector<float> params, x, d, out, grad;
  DnnlNet net;
  Net(const NetShape& shape, Precision p, int rows) : s(shape), net(s, p, rows) {
    params.resize(ParamLayout(s).total);
    init_params(s, params.data(), 3);
    x.resize(std::size_t(rows) * s.inputs());
    for (std::size_t i = 0; i < x.size(); ++i) x[i] = float(std::sin(double(i)));
    d.assign(std::size_t(rows) * s.outputs(), 1e-3f);
    out.resize(d.size());
    grad.assign(params.size(), 0.0f);
    net.set_params(params.data());
  }
};

// forward only, or forward + backward (the update's per-sample work without Adam)
void run(benchmark::State& st, const NetShape& shape, Precision p, bool backward) {
  if (p == Precision::kBf16 && !bf16_runs()) {
    st.SkipWithError("oneDNN has no bf16 matmul on this CPU (AVX-512 needed)");
    return;
  }
  omp_set_num_threads(1);
  const int rows = int(st.range(0));
  Net n(shape, p, rows);
  for (auto _ : st) {
    n.net.forward(n.x.data(), rows, n.out.data());
    if (backward) n.net.backward(n.d.data(), rows, n.grad.data());
    benchmark::DoNotOptimize(n.out.data());
    benchmark::DoNotOptimize(n.grad.data());
  }
  st.SetItemsProcessed(int64_t(rows) * st.iterations());
  if (shape.encoder == Encoder::kPaper) {
    const double flop = backward ? kUpdateFlop : kForwardFlop;
    st.counters["GFLOP/s"] =
        benchmark::Counter(double(rows) * flop * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  }
}

void BM_Forward(benchmark::State& st, Precision p) { run(st, NetShape{}, p, false); }
void BM_ForwardBackward(benchmark::State& st, Precision p) { run(st, NetShape{}, p, true); }
void BM_DefaultForward(benchmark::State& st, Precision p) { run(st, default_shape(), p, false); }
void BM_DefaultForwardBackward(benchmark::State& st, Precision p) { run(st, default_shape(), p, true); }

}  // namespace

BENCHMARK_CAPTURE(BM_Forward, fp32, Precision::kFp32)
    ->RangeMultiplier(2)
    ->Range(16, 1024)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Forward, bf16, Precision::kBf16)
    ->RangeMultiplier(2)
    ->Range(16, 1024)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ForwardBackward, fp32, Precision::kFp32)
    ->RangeMultiplier(2)
    ->Range(16, 1024)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ForwardBackward, bf16, Precision::kBf16)
    ->RangeMultiplier(2)
    ->Range(16, 1024)
    ->Unit(benchmark::kMicrosecond);

BENCHMARK_CAPTURE(BM_DefaultForward, bf16, Precision::kBf16)->Arg(128)->Arg(512)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_DefaultForwardBackward, bf16, Precision::kBf16)->Arg(512)->Unit(benchmark::kMicrosecond);
// what a CPU without bf16 runs the default preset in (train::runnable)
BENCHMARK_CAPTURE(BM_DefaultForward, fp32, Precision::kFp32)->Arg(128)->Arg(512)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_DefaultForwardBackward, fp32, Precision::kFp32)->Arg(512)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
