#include "train/policy.hpp"

#include <omp.h>

#include <cmath>
#include <cstdio>

#include "core/rng.hpp"
#include "train/ppo.hpp"

namespace airlane::train {

NetImpl parse_net_impl(const std::string& name, const std::string& field) {
  if (name == "eigen") return NetImpl::kEigen;
  if (name == "fp32") return NetImpl::kFp32;
  if (name == "bf16") return NetImpl::kBf16;
  throw core::InputError(field + ": expected fp32, bf16 or eigen, got \"" + name + "\"");
}

NetImpl runnable(NetImpl i) {
  if (i != NetImpl::kBf16 || cpu_has_bf16()) return i;
  std::fprintf(stderr, "note: this CPU has no AVX512_BF16; running fp32 instead of bf16\n");
  return NetImpl::kFp32;
}

const char* net_impl_name(NetImpl i) {
  switch (i) {
    case NetImpl::kFp32:
      return "fp32";
    case NetImpl::kBf16:
      return "bf16";
    case NetImpl::kEigen:
      return "eigen";
  }
  return "?";
}

Policy::Policy(const NetShape& shape, int threads, NetImpl impl)
    : shape_(shape), threads_(threads > 0 ? threads : omp_get_max_threads()), impl_(impl) {
  params.assign(ParamLayout(shape).total, 0.0f);
  ws_.resize(threads_);
  for (auto& w : ws_) w.resize(shape_, kChunk);
  if (impl_ != NetImpl::kEigen) {
    for (int t = 0; t < threads_; ++t)
      nets_.emplace_back(shape_, impl_ == NetImpl::kBf16 ? Precision::kBf16 : Precision::kFp32, kChunk);
    rows_out_.assign(threads_, std::vector<float>(std::size_t(kChunk) * shape_.outputs()));
  } else {
    cols_in_.assign(threads_, MatX<float>(kChunk, shape_.inputs()));
  }
  rows_in_.assign(threads_, std::vector<float>(std::size_t(kChunk) * shape_.inputs()));
}

void Policy::begin_thread(int t) {
  // each thread runs its own net: the oneDNN primitives it calls must not start a team of their
  // own (in a team of one, which is not an active region, they would take omp_get_max_threads())
  omp_set_num_threads(1);
  if (!nets_.empty()) nets_[t].set_params(params.data());
}

void Policy::infer_chunk(int t, const float* x_rows, int n, MatX<float>& out, int r0) {
  const int F = shape_.inputs(), O = shape_.outputs();
  if (nets_.empty()) {
    MatX<float>& in = cols_in_[t];
    for (int r = 0; r < n; ++r)
      for (int f = 0; f < F; ++f) in(r, f) = x_rows[std::size_t(r) * F + f];
    Workspace<float>& ws = ws_[t];
    forward<float>(shape_, params.data(), in.topRows(n), ws, n);
    out.middleRows(r0, n) = ws.out.topRows(n);
    return;
  }
  float* o = rows_out_[t].data();
  nets_[t].forward(x_rows, n, o);
  for (int k = 0; k < O; ++k)
    for (int r = 0; r < n; ++r) out(r0 + r, k) = o[std::size_t(r) * O + k];
}

void Policy::infer(const MatX<float>& x, int rows, MatX<float>& out) {
  const int n_chunk = (rows + kChunk - 1) / kChunk;
  const int F = shape_.inputs();
#pragma omp parallel num_threads(threads_)
  {
    const int t = omp_get_thread_num();
    begin_thread(t);
    // dynamic, as in the step: a chunk's outputs do not depend on the thread (each runs the same net)
#pragma omp for schedule(dynamic, 1)
    for (int c = 0; c < n_chunk; ++c) {
      int r0 = c * kChunk, n = std::min(kChunk, rows - r0);
      float* in = rows_in_[t].data();  // the chunk as row-major samples
      for (int f = 0; f < F; ++f)
        for (int r = 0; r < n; ++r) in[std::size_t(r) * F + f] = x(r0 + r, f);
      infer_chunk(t, in, n, out, r0);
    }
  }
}

void act_batch(Policy& pol, const core::BatchState& b, const core::Sector& sec, bool greedy, uint64_t seed,
               int32_t* actions, ActBatch& ab) {
  const std::size_t SP = b.n_lanes();
  const int F = sec.n_obs;
  ab.lane.clear();
  for (std::size_t i = 0; i < SP; ++i) {
    actions[i] = 1;
    if (b.active[i] != 0.0f) ab.lane.push_back(int32_t(i));
  }
  ab.n = int(ab.lane.size());
  if (ab.x.rows() < ab.n) {  // grows to the largest batch seen, then never again
    ab.x.resize(std::max<Eigen::Index>(ab.n, 2 * ab.x.rows()), F);
    ab.out.resize(ab.x.rows(), pol.shape().outputs());
  }
  ab.logp.resize(ab.x.rows());
  const int K = pol.shape().actions, n_chunk = (ab.n + kChunk - 1) / kChunk;
  // per chunk of samples, on one thread: gather their feature-major observations into rows, the
  // network, the actions (a chunk's results do not depend on the thread that computes them)
#pragma omp parallel num_threads(pol.threads())
  {
    const int t = omp_get_thread_num();
    pol.begin_thread(t);
#pragma omp for schedule(dynamic, 1)
    for (int c = 0; c < n_chunk; ++c) {
      const int a0 = c * kChunk, a1 = std::min(ab.n, a0 + kChunk);
      for (int a = a0; a < a1; ++a) {
        float* row = ab.x.data() + std::size_t(a) * F;
        const float* src = b.obs.data() + ab.lane[a];
        for (int f = 0; f < F; ++f) row[f] = src[std::size_t(f) * SP];
      }
      pol.infer_chunk(t, ab.x.data() + std::size_t(a0) * F, a1 - a0, ab.out, a0);
      for (int a = a0; a < a1; ++a) {
        float z[8], lp[8];
        for (int k = 0; k < K; ++k) z[k] = ab.out(a, k);
        log_softmax(z, K, lp);
        int choice = 0;
        if (greedy) {
          for (int k = 1; k < K; ++k)
            if (lp[k] > lp[choice]) choice = k;
        } else {
          std::size_t i = std::size_t(ab.lane[a]);
          int e = int(i % b.n_env_pad), s = int(i / b.n_env_pad);
          uint64_t step = uint64_t(b.sub_index[e]) / uint64_t(sec.n_sub);
          double u = core::draw_uniform({seed, core::Stream::kPolicySample}, b.key(e), uint32_t(b.episode[e]),
                                        core::step_slot_draw(step, s));
          double cum = 0;
          choice = K - 1;
          for (int k = 0; k < K; ++k) {
            cum += std::exp(double(lp[k]));
            if (u < cum) {
              choice = k;
              break;
            }
          }
        }
        actions[ab.lane[a]] = choice;
        ab.logp[a] = lp[choice];
      }
    }
  }
}

}  // namespace airlane::train
