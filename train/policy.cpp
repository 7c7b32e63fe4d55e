#include "train/policy.hpp"

#include <omp.h>

#include <cmath>

#include "core/rng.hpp"
#include "train/ppo.hpp"

namespace airlane::train {

Policy::Policy(const NetShape& shape, int threads) : shape_(shape), threads_(threads > 0 ? threads : omp_get_max_threads()) {
  params.assign(ParamLayout(shape).total, 0.0f);
  ws_.resize(threads_);
  for (auto& w : ws_) w.resize(shape_, kChunk);
}

void Policy::infer(const MatX<float>& x, int rows, MatX<float>& out) {
  const int n_chunk = (rows + kChunk - 1) / kChunk;
#pragma omp parallel for schedule(static) num_threads(threads_)
  for (int c = 0; c < n_chunk; ++c) {
    Workspace<float>& ws = ws_[omp_get_thread_num()];
    int r0 = c * kChunk, n = std::min(kChunk, rows - r0);
    forward<float>(shape_, params.data(), x.middleRows(r0, n), ws, n);
    out.middleRows(r0, n) = ws.out.topRows(n);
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
  // gather the feature-major observations into sample rows
  for (int f = 0; f < F; ++f) {
    const float* src = b.obs.data() + std::size_t(f) * SP;
    float* dst = ab.x.col(f).data();
    for (int a = 0; a < ab.n; ++a) dst[a] = src[ab.lane[a]];
  }
  pol.infer(ab.x, ab.n, ab.out);
  const int K = pol.shape().actions;
  for (int a = 0; a < ab.n; ++a) {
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
      double u = core::draw_uniform({seed, core::Stream::kPolicySample}, uint32_t(e), uint32_t(b.episode[e]),
                                    step * core::Sector::kMaxSlots + uint64_t(s));
      double c = 0;
      choice = K - 1;
      for (int k = 0; k < K; ++k) {
        c += std::exp(double(lp[k]));
        if (u < c) {
          choice = k;
          break;
        }
      }
    }
    actions[ab.lane[a]] = choice;
    ab.logp[a] = lp[choice];
  }
}

}  // namespace airlane::train
