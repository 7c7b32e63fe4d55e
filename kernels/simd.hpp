// The few SIMD wrappers the kernels need. One kernel body is written once as a template over
// T = float (the scalar reference, one lane at a time) or T = VF (an xsimd batch of lanes).
// Every operation here is exactly rounded IEEE (+ - * / sqrt, compares, selects), so with
// -ffp-contract=off both instantiations give bit-identical results.
#pragma once
#include <cstdint>

#ifndef AIRLANE_NO_SIMD
#include <xsimd/xsimd.hpp>
#endif

namespace airlane::kernels {

#ifndef AIRLANE_NO_SIMD
using VF = xsimd::batch<float>;
using VI = xsimd::batch<int32_t>;
using VM = xsimd::batch_bool<float>;
#else
using VF = float;  // the scalar fallback build: "simd" variants run on plain floats
using VI = int32_t;
using VM = bool;
#endif

template <class T>
struct Lanes;

template <>
struct Lanes<float> {
  using M = bool;
  static constexpr int kWidth = 1;
  static float load(const float* p) { return *p; }
  static void store(float* p, float v) { *p = v; }
};

#ifndef AIRLANE_NO_SIMD
template <>
struct Lanes<VF> {
  using M = VM;
  static constexpr int kWidth = int(VF::size);
  static VF load(const float* p) { return VF::load_aligned(p); }
  static void store(float* p, VF v) { v.store_aligned(p); }
};
#endif

template <class T>
using MaskOf = typename Lanes<T>::M;

inline float select(bool m, float a, float b) { return m ? a : b; }
inline double select(bool m, double a, double b) { return m ? a : b; }
inline bool any(bool m) { return m; }
inline bool mask_and(bool a, bool b) { return a && b; }
inline bool mask_or(bool a, bool b) { return a || b; }
#ifndef AIRLANE_NO_SIMD
inline VF select(VM m, VF a, VF b) { return xsimd::select(m, a, b); }
inline bool any(VM m) { return xsimd::any(m); }
inline VM mask_and(VM a, VM b) { return a & b; }
inline VM mask_or(VM a, VM b) { return a | b; }
#endif

// min/max as a compare and a select, identical in both variants (no NaN-handling differences)
template <class T>
inline T vmin(T a, T b) {
  return select(a < b, a, b);
}
template <class T>
inline T vmax(T a, T b) {
  return select(a > b, a, b);
}
template <class T>
inline T vsqrt(T a);
template <>
inline float vsqrt<float>(float a) {
  return __builtin_sqrtf(a);
}
#ifndef AIRLANE_NO_SIMD
template <>
inline VF vsqrt<VF>(VF a) {
  return xsimd::sqrt(a);
}
#endif

// calls f(lane) for every set lane of a mask covering lanes [e, e + width)
template <class F>
inline void for_set_lanes(bool m, int e, F&& f) {
  if (m) f(e);
}
#ifndef AIRLANE_NO_SIMD
template <class F>
inline void for_set_lanes(VM m, int e, F&& f) {
  alignas(64) float tmp[VF::size];
  xsimd::select(m, VF(1.0f), VF(0.0f)).store_aligned(tmp);
  for (int k = 0; k < int(VF::size); ++k) {
    if (tmp[k] != 0.0f) f(e + k);
  }
}
#endif

// v[base + idx[lane]] for float-valued slot indices (idx < 0 gives 0); base is lane-relative
inline float gather_slot(const float* base_of_lane0, float slot, int stride, int lane0) {
  return slot < 0.0f ? 0.0f : base_of_lane0[int(slot) * stride + lane0];
}
#ifndef AIRLANE_NO_SIMD
inline VF gather_slot(const float* base_of_lane0, VF slot, int stride, int lane0) {
  alignas(64) static constexpr int32_t kIota[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
  VM valid = slot >= VF(0.0f);
  VI s = xsimd::batch_cast<int32_t>(xsimd::select(valid, slot, VF(0.0f)));
  VI idx = s * VI(stride) + VI::load_aligned(kIota) + VI(lane0);
  // xsimd 8.1 emulates gathers lane by lane; use the hardware gather where there is one
#if defined(__AVX512F__)
  return xsimd::select(valid, VF(_mm512_i32gather_ps(__m512i(idx), base_of_lane0, 4)), VF(0.0f));
#elif defined(__AVX2__)
  return xsimd::select(valid, VF(_mm256_i32gather_ps(base_of_lane0, __m256i(idx), 4)), VF(0.0f));
#else
  return xsimd::select(valid, VF::gather(base_of_lane0, idx), VF(0.0f));
#endif
}
#endif

// table[int(idx)] for float-valued indices >= 0 (a small per-sector table)
inline float gather_table(const float* table, float idx) { return table[int(idx)]; }
#ifndef AIRLANE_NO_SIMD
inline VF gather_table(const float* table, VF idx) {
  VI k = xsimd::batch_cast<int32_t>(idx);
#if defined(__AVX512F__)
  return VF(_mm512_i32gather_ps(__m512i(k), table, 4));
#elif defined(__AVX2__)
  return VF(_mm256_i32gather_ps(table, __m256i(k), 4));
#else
  return VF::gather(table, k);
#endif
}
#endif

}  // namespace airlane::kernels
