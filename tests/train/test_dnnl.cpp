// The oneDNN network against the Eigen reference on the same inputs, per tensor as the relative
// L2 difference ||got - want|| / ||want||.
// fp32: products are summed in another order (oneDNN's blocking), so the two agree to float
//   rounding, not bitwise: measured ~5e-7; bound 1e-5 (a wrong index, term or mask gives ~1).
// bf16: every matmul input is rounded to 8 mantissa bits (2^-9 relative): outputs measured 3e-3,
//   bound 1e-2. Gradients of the lower layers measured 3-6%: a pre-activation within rounding of
//   zero takes the other side of its ReLU, and each such flip is a full-size difference in the
//   gradient (~0.3% of the gates flip: sqrt(0.003) ~ 5%). Bound 0.1, still far below a bug.
#include <doctest/doctest.h>
#include <omp.h>

#include <pthread.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <random>
#include <stdexcept>
#include <thread>

#include "train/dnnl_net.hpp"
#include "train/mlp.hpp"

using namespace airlane::train;

namespace {

struct Ref {
  std::vector<float> params, out, grad;
};

// the Eigen path's outputs and gradient for x (n rows) and a fixed d_out
Ref eigen_ref(const NetShape& s, const std::vector<float>& params, const std::vector<float>& x, int n,
              const std::vector<float>& d_out) {
  MatX<float> xm(n, s.inputs());
  for (int r = 0; r < n; ++r)
    for (int f = 0; f < s.inputs(); ++f) xm(r, f) = x[std::size_t(r) * s.inputs() + f];
  Workspace<float> ws;
  ws.resize(s, n);
  forward<float>(s, params.data(), xm, ws, n);
  Ref ref;
  ref.out.resize(std::size_t(n) * 4);
  for (int r = 0; r < n; ++r)
    for (int k = 0; k < 4; ++k) {
      ref.out[std::size_t(r) * 4 + k] = ws.out(r, k);
      ws.d_out(r, k) = d_out[std::size_t(r) * 4 + k];
    }
  ref.grad.assign(params.size(), 0.0f);
  backward<float>(s, params.data(), xm, ws, n, ref.grad.data());
  return ref;
}

// || got - want || / || want || (L2 over the tensor)
void check_close(const std::vector<float>& got, const std::vector<float>& want, double rel, const std::string& what) {
  REQUIRE(got.size() == want.size());
  double num = 0, den = 0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    num += (double(got[i]) - want[i]) * (double(got[i]) - want[i]);
    den += double(want[i]) * want[i];
  }
  double r = std::sqrt(num / std::max(den, 1e-300));
  INFO(what << ": relative L2 difference " << r);
  CHECK(r <= rel);
}

void compare(Precision prec, double rel_out, double rel_grad, int n, NetShape s = NetShape(), int rows = kDnnlRows) {
  if (prec == Precision::kBf16 && !bf16_runs()) {  // an AVX2 CPU: refused with a clear message, not run
    CHECK_THROWS_WITH_AS(DnnlNet(s, prec, rows), doctest::Contains("no bf16 matmul on this CPU"), std::runtime_error);
    MESSAGE("bf16 skipped: oneDNN has no bf16 matmul on this CPU");
    return;
  }
  std::vector<float> params(ParamLayout(s).total);
  init_params(s, params.data(), 3);
  // non-zero biases, so that the bias terms are checked too
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1, 1);
  ParamLayout L(s);
  for (const auto& t : L.tensors)
    if (t.cols == 1)
      for (std::size_t i = 0; i < t.size(); ++i) params[t.offset + i] = 0.1f * u(rng);
  std::vector<float> x(std::size_t(n) * s.inputs()), d_out(std::size_t(n) * 4);
  for (float& v : x) v = u(rng);  // attention: each neighbour real with probability 1/2 (its feature 1 > 0)
  // output gradients with a non-zero mean: a bias gradient is a sum over rows, and a sum that
  // cancels to near zero would make any summation order look wrong relative to it
  for (float& v : d_out) v = 0.5f + u(rng);
  Ref ref = eigen_ref(s, params, x, n, d_out);
  DnnlNet net(s, prec, rows);
  net.set_params(params.data());
  std::vector<float> out(std::size_t(n) * 4), grad(params.size(), 0.0f);
  for (int r0 = 0; r0 < n; r0 += rows) {
    int m = std::min(rows, n - r0);
    net.forward(x.data() + std::size_t(r0) * s.inputs(), m, out.data() + std::size_t(r0) * 4);
    net.backward(d_out.data() + std::size_t(r0) * 4, m, grad.data());
  }
  check_close(out, ref.out, rel_out, "outputs");
  // per tensor: each has its own scale
  for (const auto& t : L.tensors) {
    std::vector<float> g(grad.begin() + t.offset, grad.begin() + t.offset + t.size());
    std::vector<float> w(ref.grad.begin() + t.offset, ref.grad.begin() + t.offset + t.size());
    check_close(g, w, rel_grad, t.name);
  }
}

}  // namespace

TEST_CASE("oneDNN fp32 network == Eigen reference to float rounding (a partial last chunk included)") {
  compare(Precision::kFp32, 1e-5, 1e-5, 3 * kDnnlRows + 37);
}

TEST_CASE("oneDNN bf16 network == Eigen reference within bf16 rounding") {
  compare(Precision::kBf16, 1e-2, 0.1, 2 * kDnnlRows + 5);
}

TEST_CASE("the learner's tail networks (64, 32, 16 rows) == Eigen reference, a partial chunk included") {
  for (int rows : {64, 32, 16}) {
    INFO("rows " << rows);
    compare(Precision::kFp32, 1e-5, 1e-5, 2 * rows + 7, NetShape(), rows);
    compare(Precision::kBf16, 1e-2, 0.1, rows + 5, NetShape(), rows);
  }
}

TEST_CASE("attention encoder (Eigen, fp32) + oneDNN trunk == the Eigen network") {
  NetShape s;
  s.encoder = Encoder::kAttention;
  s.nb = 8 * NetShape::kNbFeatures;
  compare(Precision::kFp32, 1e-5, 1e-5, 2 * kDnnlRows + 37, s);
  compare(Precision::kBf16, 1e-2, 0.1, kDnnlRows + 5, s);
}

TEST_CASE("oneDNN network: the same inputs give the same bits, call after call") {
  NetShape s;
  std::vector<float> params(ParamLayout(s).total);
  init_params(s, params.data(), 9);
  std::vector<float> x(std::size_t(kDnnlRows) * s.inputs(), 0.25f), d(std::size_t(kDnnlRows) * 4, 0.5f);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = float(std::sin(double(i)));
  for (Precision p : {Precision::kFp32, Precision::kBf16}) {
    if (p == Precision::kBf16 && !bf16_runs()) continue;  // (compare() checks the refusal)
    DnnlNet a(s, p, kDnnlRows), b(s, p, kDnnlRows);
    a.set_params(params.data());
    b.set_params(params.data());
    std::vector<float> oa(d.size()), ob(d.size()), ga(params.size(), 0.0f), gb(params.size(), 0.0f);
    a.forward(x.data(), kDnnlRows, oa.data());
    a.backward(d.data(), kDnnlRows, ga.data());
    b.forward(x.data(), kDnnlRows, ob.data());
    b.backward(d.data(), kDnnlRows, gb.data());
    CHECK(oa == ob);
    CHECK(ga == gb);
  }
  MESSAGE("oneDNN implementations: " << DnnlNet(s, Precision::kFp32, kDnnlRows).impl_info());
  if (bf16_runs())
    MESSAGE("bf16: " << DnnlNet(s, Precision::kBf16, kDnnlRows).impl_info()
                     << std::string(cpu_has_bf16() ? "" : " (emulated)"));
}

TEST_CASE("oneDNN networks of the same shape on two threads at once give each its single-thread bits") {
  // the learner and the policy run one DnnlNet per thread; nets of one shape must not share any
  // working memory (oneDNN's primitive cache would hand both threads one primitive)
  NetShape s;
  std::vector<float> params(ParamLayout(s).total);
  init_params(s, params.data(), 4);
  for (int rows : {16, kDnnlRows}) {
    INFO("rows " << rows);
    std::vector<std::vector<float>> x(2), out(2), grad(2);
    std::vector<float> d(std::size_t(rows) * 4, 0.25f);
    // the references one after the other, inside a parallel region as the learner calls them
    // (oneDNN then runs each call on the calling thread alone)
#pragma omp parallel num_threads(2)
#pragma omp single
    for (int t = 0; t < 2; ++t) {
      x[t].resize(std::size_t(rows) * s.inputs());
      for (std::size_t i = 0; i < x[t].size(); ++i) x[t][i] = float(std::sin(double(i) + t));
      DnnlNet net(s, Precision::kFp32, rows);
      net.set_params(params.data());
      out[t].resize(d.size());
      grad[t].assign(params.size(), 0.0f);
      net.forward(x[t].data(), rows, out[t].data());
      net.backward(d.data(), rows, grad[t].data());
    }
    int mismatches = 0;
#pragma omp parallel num_threads(2) reduction(+ : mismatches)
    {
      const int t = omp_get_thread_num();
      DnnlNet net(s, Precision::kFp32, rows);
      net.set_params(params.data());
      std::vector<float> o(d.size()), g(params.size());
      for (int rep = 0; rep < 300; ++rep) {
        std::fill(g.begin(), g.end(), 0.0f);
        net.forward(x[t].data(), rows, o.data());
        net.backward(d.data(), rows, g.data());
        mismatches += (o != out[t]) + (g != grad[t]);
      }
    }
    CHECK(mismatches == 0);
  }
}

namespace {
// the thread under test and its stack, and what the probe saw (async-signal-safe: lock-free atomics)
std::atomic<const char*> g_stack_lo{nullptr}, g_stack_hi{nullptr};
std::atomic<long> g_handled{0}, g_off_stack{0};
extern "C" void stack_probe(int) {
  char here;  // on whatever stack the kernel built this handler's frame
  const char* lo = g_stack_lo.load();
  if (!lo) return;
  ++g_handled;
  if (&here < lo || &here >= g_stack_hi.load()) ++g_off_stack;
}
}  // namespace

TEST_CASE("a signal never runs its handler on a thread inside oneDNN with the stack pointer off its stack") {
  // oneDNN 2.6's jit gemm kernels (fp32 and its bf16 fallback) point rsp into the heap while they run
  // (oneDNN issue #4845, fixed in 3.11): a handler run there writes its frame over heap memory, which
  // crashed `airlane train` now and then on SIGTERM. DnnlNet defers signals over its calls.
  NetShape s;
  std::vector<float> params(ParamLayout(s).total);
  init_params(s, params.data(), 5);
  struct sigaction sa {
  }, old{};
  sa.sa_handler = stack_probe;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGUSR2, &sa, &old);
  g_handled = 0, g_off_stack = 0;
  std::atomic<bool> done{false};
  std::thread compute([&] {
    omp_set_num_threads(1);  // oneDNN runs on this thread alone
    pthread_attr_t attr;
    void* addr = nullptr;
    std::size_t size = 0;
    pthread_getattr_np(pthread_self(), &attr);
    pthread_attr_getstack(&attr, &addr, &size);
    pthread_attr_destroy(&attr);
    DnnlNet net(s, Precision::kFp32, kDnnlRows);
    net.set_params(params.data());
    std::vector<float> x(std::size_t(kDnnlRows) * s.inputs()), o(std::size_t(kDnnlRows) * 4), g(params.size());
    for (std::size_t i = 0; i < x.size(); ++i) x[i] = float(std::sin(double(i)));
    g_stack_hi = static_cast<const char*>(addr) + size;
    g_stack_lo = static_cast<const char*>(addr);
    for (int rep = 0; rep < 400; ++rep) {
      net.forward(x.data(), kDnnlRows, o.data());
      net.backward(o.data(), kDnnlRows, g.data());
    }
    g_stack_lo = nullptr;
    done = true;
  });
  while (!done) {
    pthread_kill(compute.native_handle(), SIGUSR2);
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
  compute.join();
  sigaction(SIGUSR2, &old, nullptr);
  MESSAGE("signals handled: " << g_handled.load() << ", off the thread's stack: " << g_off_stack.load());
  CHECK(g_handled > 0);
  CHECK(g_off_stack == 0);
}
