// counter-based random numbers (Philox4x32-10, Salmon et al. 2011): a draw is a pure function
// of (seed, stream, env, episode, index), so results never depend on thread count, SIMD width
// or batch size.
#pragma once
#include <array>
#include <cmath>
#include <cstdint>

namespace airlane::core {

using Philox4x32 = std::array<uint32_t, 4>;

// one Philox4x32-10 block for a 128-bit counter and a 64-bit key
inline Philox4x32 philox4x32_10(Philox4x32 ctr, std::array<uint32_t, 2> key) {
  constexpr uint32_t kM0 = 0xD2511F53u, kM1 = 0xCD9E8D57u;
  constexpr uint32_t kW0 = 0x9E3779B9u, kW1 = 0xBB67AE85u;
  for (int round = 0; round < 10; ++round) {
    uint64_t p0 = uint64_t(kM0) * ctr[0];
    uint64_t p1 = uint64_t(kM1) * ctr[2];
    ctr = {uint32_t(p1 >> 32) ^ ctr[1] ^ key[0], uint32_t(p1), uint32_t(p0 >> 32) ^ ctr[3] ^ key[1], uint32_t(p0)};
    key[0] += kW0;
    key[1] += kW1;
  }
  return ctr;
}

// what a draw is for; part of the key so streams never overlap, and every consumer has its own
enum class Stream : uint32_t {
  kSpawn = 1,         // (instance, episode, route << 32 | arrival)
  kInitialSpeed = 2,  // (instance, episode, aircraft id)
  kRandomPolicy = 3,  // (instance, episode, decision step * 64 + word)
  kPolicySample = 4,  // (instance, episode, step_slot_draw(decision step, slot)) (core/sector.hpp)
  kWeightInit = 5,    // (0, tensor, element)
  kShuffle = 6,       // (0, iteration, epoch << 40 | position)
  kBenchInputs = 7,   // (0, 0, sample * 64 + feature)
  kGenerate = 8,      // (0, attempt, draw index): scenario generate
  // the uncertain world (every draw a pure function of instance, episode, step, slot, purpose)
  kSurveillance = 9,  // (instance, episode, step_slot_draw(decision step, slot) * 4 + block): report errors, dropout
  kPilot = 10,        // (instance, episode, step_slot_draw(decision step, slot)): response delay, ignore
  kFlight = 11,       // (instance, episode, aircraft id): held errors, uncooperative
  kWorld = 12,        // (instance, episode, word): the episode's levels and wind
  kType = 13,         // (instance, episode, aircraft id): a mixed route's type draw
};

struct RngKey {
  uint64_t seed;
  Stream stream;
};

// 128 random bits for (env, episode, index)
inline Philox4x32 draw_bits(RngKey k, uint32_t env, uint32_t episode, uint64_t index) {
  std::array<uint32_t, 2> key = {uint32_t(k.seed), uint32_t(k.seed >> 32) ^ (uint32_t(k.stream) * 0x85EBCA6Bu)};
  return philox4x32_10({env, episode, uint32_t(index), uint32_t(index >> 32)}, key);
}

// uniform double in [0, 1) from 53 bits
inline double draw_uniform(RngKey k, uint32_t env, uint32_t episode, uint64_t index) {
  Philox4x32 r = draw_bits(k, env, episode, index);
  uint64_t bits = (uint64_t(r[0]) << 21) ^ (uint64_t(r[1]) >> 11);
  return double(bits & ((uint64_t(1) << 53) - 1)) * 0x1.0p-53;
}

// two independent standard normals from the 128 bits of one block (Box-Muller on two 53-bit
// uniforms, in double through libm: the scalar and the SIMD step call this same code)
inline void normals_from(const Philox4x32& r, double& n0, double& n1) {
  uint64_t a = (uint64_t(r[0]) << 21) ^ (uint64_t(r[1]) >> 11);
  uint64_t c = (uint64_t(r[2]) << 21) ^ (uint64_t(r[3]) >> 11);
  double u0 = (double(a & ((uint64_t(1) << 53) - 1)) + 0.5) * 0x1.0p-53;  // (0, 1): log is finite
  double u1 = double(c & ((uint64_t(1) << 53) - 1)) * 0x1.0p-53;
  double rad = std::sqrt(-2.0 * std::log(u0));
  constexpr double kTwoPi = 6.283185307179586476925286766559;
  n0 = rad * std::cos(kTwoPi * u1);
  n1 = rad * std::sin(kTwoPi * u1);
}

// a uniform in [0, 1) from 32 bits
inline double uniform_from(uint32_t w) { return double(w) * 0x1.0p-32; }

}  // namespace airlane::core
