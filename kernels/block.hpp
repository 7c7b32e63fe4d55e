// What every kernel body shares: loads and stores of one lane group of a slot field, and the
// scan that lets a kernel skip slots no instance of its block uses. Internal to kernels/.
#pragma once
#include <array>
#include <limits>

#include "core/assert.hpp"
#include "core/batch.hpp"
#include "kernels/simd.hpp"
#include "kernels/step.hpp"

namespace airlane::kernels {

inline constexpr float kInf = std::numeric_limits<float>::infinity();
inline constexpr int kMaxNeighbours = core::Sector::kMaxNeighbours;

template <class T>
constexpr int kW = Lanes<T>::kWidth;

// a block is a whole number of the widest lane groups, and a lane group never straddles instances
static_assert(kBlockEnvs % core::kEnvAlign == 0, "a block must hold whole aligned lane groups");
static_assert(core::kEnvAlign % Lanes<VF>::kWidth == 0, "instance padding must be a multiple of the SIMD width");

template <class T>
T ld(const core::AlignedVec<float>& v, std::size_t i) {
  return Lanes<T>::load(v.data() + i);
}
template <class T>
void st(core::AlignedVec<float>& v, std::size_t i, T x) {
  Lanes<T>::store(v.data() + i, x);
}

// a store that bypasses the caches (whole 64-byte lines: the obs rows are written once per step
// and read by someone else later); scalar: a plain store
inline void st_stream(core::AlignedVec<float>& v, std::size_t i, float x) { v[i] = x; }
#ifndef AIRLANE_NO_SIMD
inline void st_stream(core::AlignedVec<float>& v, std::size_t i, VF x) {
#if defined(__AVX512F__)
  _mm512_stream_ps(v.data() + i, x);
#elif defined(__AVX2__)
  _mm256_stream_ps(v.data() + i, x);
#else
  x.store_aligned(v.data() + i);
#endif
}
#endif
// after a kernel's streamed stores: they are ordered before the stores that follow (the step's
// join then makes them visible to the other threads)
inline void stream_fence() {
#if !defined(AIRLANE_NO_SIMD) && (defined(__AVX512F__) || defined(__AVX2__))
  _mm_sfence();
#endif
}

// which slots hold an aircraft in some instance of the block (lets whole slots be skipped)
template <class T>
void slots_in_use(const core::BatchState& b, Block blk, std::array<bool, core::Sector::kMaxSlots>& used) {
  const T one(1.0f);
  for (int s = 0; s < b.n_slot; ++s) {
    bool any_active = false;
    for (int e = blk.e0; e < blk.e1; e += kW<T>)
      any_active = any_active || any(ld<T>(b.active, b.slot_index(s, e)) == one);
    used[s] = any_active;
  }
}

// the stage kernels for one lane type: run_block<T> calls these (the scalar reference for float)
template <class T>
struct Stages;
template <>
struct Stages<float> {
  static constexpr auto begin_step = begin_step_scalar;
  static constexpr auto kinematics = kinematics_scalar;
  static constexpr auto spawn_exit = spawn_exit_scalar;
  static constexpr auto near_pairs = near_pairs_scalar;
  static constexpr auto separation = separation_scalar;
  static constexpr auto observe = observe_scalar;
  static constexpr auto reward = reward_scalar;
};
#ifndef AIRLANE_NO_SIMD
template <>
struct Stages<VF> {
  static constexpr auto begin_step = begin_step_simd;
  static constexpr auto kinematics = kinematics_simd;
  static constexpr auto spawn_exit = spawn_exit_simd;
  static constexpr auto near_pairs = near_pairs_simd;
  static constexpr auto separation = separation_simd;
  static constexpr auto observe = observe_simd;
  static constexpr auto reward = reward_simd;
};
#endif

}  // namespace airlane::kernels
