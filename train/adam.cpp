#include "train/adam.hpp"

#include <algorithm>
#include <cmath>

#include <xsimd/xsimd.hpp>

namespace airlane::train {

double global_norm(const float* g, std::size_t n, int threads) {
  // fixed parts, each summed over 8 interleaved accumulators, then the parts in order: the same
  // sum on any number of threads, and no single chain of dependent adds
  constexpr int kParts = 64, kLanes = 8;
  const std::size_t part = (n + kParts - 1) / kParts;
  double partial[kParts];
#pragma omp parallel for schedule(dynamic, 4) num_threads(threads) if (threads > 1 && n >= kParallelMinParams)
  for (int k = 0; k < kParts; ++k) {
    const std::size_t lo = std::min(n, std::size_t(k) * part), hi = std::min(n, lo + part);
    double acc[kLanes] = {};
    std::size_t i = lo;
    for (; i + kLanes <= hi; i += kLanes)
      for (int l = 0; l < kLanes; ++l) acc[l] += double(g[i + l]) * double(g[i + l]);
    for (; i < hi; ++i) acc[0] += double(g[i]) * double(g[i]);
    double s = 0;
    for (double a : acc) s += a;
    partial[k] = s;
  }
  double s = 0;
  for (double p : partial) s += p;
  return std::sqrt(s);
}

void clip_to_norm(float* g, std::size_t n, double norm, double max_norm) {
  double coef = max_norm / (norm + 1e-6);
  if (coef < 1.0) {
    float c = float(coef);
    for (std::size_t i = 0; i < n; ++i) g[i] *= c;
  }
}

double clip_global_norm(float* g, std::size_t n, double max_norm) {
  double norm = global_norm(g, n);
  clip_to_norm(g, n, norm, max_norm);
  return norm;
}

void adam_step(const AdamConfig& cfg, AdamState& st, float* p, const float* g, std::size_t n, float lr, int threads) {
  st.t++;
  const float b1 = cfg.beta1, b2 = cfg.beta2;
  const float bc1 = 1.0f - float(std::pow(double(b1), double(st.t)));
  const float bc2 = 1.0f - float(std::pow(double(b2), double(st.t)));
  const float step = lr / bc1, inv_sqrt_bc2 = 1.0f / std::sqrt(bc2);
  // in blocks, xsimd lanes then a scalar tail: the same operations in the same order as one element
  // at a time (std::sqrt in a plain loop stays scalar, for errno; Eigen's array sqrt is approximate)
  using V = xsimd::batch<float>;
  constexpr std::ptrdiff_t kBlock = 4096, W = std::ptrdiff_t(V::size);
  const std::ptrdiff_t N = std::ptrdiff_t(n), nb = (N + kBlock - 1) / kBlock;
  const float eps = cfg.eps;
  float* m = st.m.data();
  float* v = st.v.data();
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) if (threads > 1 && n >= kParallelMinParams)
  for (std::ptrdiff_t k = 0; k < nb; ++k) {
    const std::ptrdiff_t lo = k * kBlock, hi = std::min(N, lo + kBlock);
    std::ptrdiff_t i = lo;
    for (; i + W <= hi; i += W) {
      const V gi = V::load_unaligned(g + i);
      const V mi = V(b1) * V::load_unaligned(m + i) + V(1.0f - b1) * gi;
      const V vi = V(b2) * V::load_unaligned(v + i) + V(1.0f - b2) * gi * gi;
      mi.store_unaligned(m + i);
      vi.store_unaligned(v + i);
      (V::load_unaligned(p + i) - V(step) * mi / (xsimd::sqrt(vi) * V(inv_sqrt_bc2) + V(eps))).store_unaligned(p + i);
    }
    for (; i < hi; ++i) {
      m[i] = b1 * m[i] + (1.0f - b1) * g[i];
      v[i] = b2 * v[i] + (1.0f - b2) * g[i] * g[i];
      p[i] -= step * m[i] / (std::sqrt(v[i]) * inv_sqrt_bc2 + eps);
    }
  }
}

}  // namespace airlane::train
