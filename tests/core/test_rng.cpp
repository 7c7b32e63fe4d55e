#include <doctest/doctest.h>

#include <set>

#include "core/rng.hpp"
#include "core/sector.hpp"

using namespace airlane::core;

TEST_CASE("Philox4x32-10 known-answer vectors (Random123 kat_vectors)") {
  auto z = philox4x32_10({0, 0, 0, 0}, {0, 0});
  CHECK(z == Philox4x32{0x6627e8d5u, 0xe169c58du, 0xbc57ac4cu, 0x9b00dbd8u});
  auto f = philox4x32_10({0xffffffffu, 0xffffffffu, 0xffffffffu, 0xffffffffu}, {0xffffffffu, 0xffffffffu});
  CHECK(f == Philox4x32{0x408f276du, 0x41c83b0eu, 0xa20bc7c6u, 0x6d5451fdu});
  auto p = philox4x32_10({0x243f6a88u, 0x85a308d3u, 0x13198a2eu, 0x03707344u}, {0xa4093822u, 0x299f31d0u});
  CHECK(p == Philox4x32{0xd16cfe09u, 0x94fdccebu, 0x5001e420u, 0x24126ea1u});
}

TEST_CASE("draws are a pure function of their key and differ across keys") {
  RngKey k{42, Stream::kSpawn};
  CHECK(draw_uniform(k, 3, 7, 11) == draw_uniform(k, 3, 7, 11));
  std::set<double> seen;
  for (uint32_t env = 0; env < 4; ++env)
    for (uint32_t ep = 0; ep < 4; ++ep)
      for (uint64_t i = 0; i < 4; ++i) seen.insert(draw_uniform(k, env, ep, i));
  CHECK(seen.size() == 64);
  CHECK(draw_uniform({43, Stream::kSpawn}, 0, 0, 0) != draw_uniform(k, 0, 0, 0));
  CHECK(draw_uniform({42, Stream::kRandomPolicy}, 0, 0, 0) != draw_uniform(k, 0, 0, 0));
}

TEST_CASE("uniform draws have the moments of U[0,1)") {
  double sum = 0, sum2 = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    double u = draw_uniform({7, Stream::kSpawn}, 0, 0, uint64_t(i));
    REQUIRE(u >= 0.0);
    REQUIRE(u < 1.0);
    sum += u;
    sum2 += u * u;
  }
  CHECK(sum / n == doctest::Approx(0.5).epsilon(0.01));
  CHECK(sum2 / n - (sum / n) * (sum / n) == doctest::Approx(1.0 / 12).epsilon(0.02));
}

TEST_CASE("per-slot draw indices: the old layout below 1,024 slots, distinct up to the slot bound") {
  CHECK(step_slot_draw(7, 5) == 7 * 1024 + 5);  // sectors under 1,024 slots draw what they drew
  CHECK(step_slot_draw(0, 1023) == 1023);
  std::set<uint64_t> seen;
  for (uint64_t step = 0; step < 4; ++step)
    for (int s = 0; s < Sector::kMaxSlots; ++s) seen.insert(step_slot_draw(step, s));
  CHECK(seen.size() == std::size_t(4 * Sector::kMaxSlots));
}
