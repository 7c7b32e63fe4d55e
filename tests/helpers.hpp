// shared test helpers: small hand-made sectors and direct placement of aircraft
#pragma once
#include <doctest/doctest.h>
#include <fmt/format.h>

#include <string>
#include <vector>

#include "core/batch.hpp"
#include "core/scenario.hpp"
#include "core/sector.hpp"
#include "kernels/events.hpp"
#include "kernels/rules.hpp"
#include "kernels/step.hpp"

namespace airlane::test {

// under a sanitizer (ASan, TSan) the long randomised checks fly an eighth of their seeds and the
// dense sector's first steps: that build looks for memory errors and races, which the first seeds
// find as well as the last (the bits themselves are proven by the optimized and portable builds)
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
inline constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif
#else
inline constexpr bool kSanitized = false;
#endif
inline int sanitized_seeds(int seeds) { return kSanitized ? (seeds + 7) / 8 : seeds; }
// a long check's size (steps, instances): `full`, or `reduced` under a sanitizer
inline int unless_sanitized(int full, int reduced) { return kSanitized ? reduced : full; }

// the error text of a scenario document that does not build, "" when it builds
inline std::string error_of(const std::string& text) {
  try {
    core::build_sector(core::parse_scenario(text, "f.json"));
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "";
}

// routes given as waypoint lists; every route spawns one aircraft at t = 0 and then none for a
// long time, so a test owns the traffic
inline core::Scenario make_scenario(const std::vector<std::vector<core::Point>>& routes, int aircraft = -1,
                                    double gap_s = 100000) {
  core::Scenario s;
  s.name = "test";
  for (std::size_t r = 0; r < routes.size(); ++r) {
    core::Route rt;
    rt.name = fmt::format("T{}", r + 1);
    rt.waypoints = routes[r];
    rt.arrival.choices_s = {gap_s};
    s.routes.push_back(rt);
  }
  s.aircraft_per_episode = aircraft < 0 ? int(routes.size()) : aircraft;
  return s;
}

// puts the aircraft of slot s (instance e) at `along` nm with TAS `tas_kt`, position from the route
inline void place(core::BatchState& b, const core::Sector& sec, int s, int e, double along, double tas_kt) {
  std::size_t i = b.slot_index(s, e);
  REQUIRE(b.active[i] == 1.0f);
  b.along[i] = float(along);
  b.tas[i] = b.tas_cmd[i] = float(tas_kt);
  core::Point p = kernels::position(sec, sec.slot_route[s], along);
  b.x[i] = float(p.x_nm);
  b.y[i] = float(p.y_nm);
}

inline void step_all(core::BatchState& b, const core::Sector& sec, int action,
                     kernels::Impl impl = kernels::Impl::kSimd) {
  core::AlignedVec<int32_t> a(b.n_lanes(), action);
  kernels::step(b, sec, a.data(), impl, 1);
}

inline std::string data_path(const std::string& rel) { return std::string(AIRLANE_SOURCE_DIR) + "/" + rel; }

}  // namespace airlane::test

namespace airlane::test {

// a new aircraft in slot s of instance e at `along` with `tas_kt`. Not kernels::spawn_due on
// purpose: that one spawns at along 0 into the route's lowest free slot, at the arrival time the
// keyed draws give, within the episode's aircraft budget; these tests need a chosen slot, place,
// speed and moment. What the kernels read of a new aircraft is set here the same way (active, id,
// initial TAS, counts); the spawn itself is tested on its own in test_episode.cpp.
inline void add_aircraft(core::BatchState& b, const core::Sector& sec, int s, int e, double along, double tas_kt) {
  std::size_t i = b.slot_index(s, e);
  REQUIRE(b.active[i] == 0.0f);
  b.active[i] = 1.0f;
  b.ac_id[i] = b.next_ac_id[e]++;
  b.tas_init[i] = float(tas_kt);
  b.n_active[e]++;
  b.current[e].spawned++;
  place(b, sec, s, e, along, tas_kt);
}

// a batch with no traffic at all: every spawn pushed beyond the test's horizon
inline void clear_traffic(core::BatchState& b, const core::Sector& sec) {
  for (int e = 0; e < b.n_env; ++e) {
    for (int s = 0; s < b.n_slot; ++s) {
      std::size_t i = b.slot_index(s, e);
      if (b.active[i] != 0.0f) {
        b.active[i] = 0.0f;
        b.n_active[e]--;
      }
    }
    for (int r = 0; r < b.n_route; ++r) b.next_spawn_sub[std::size_t(r) * b.n_env_pad + e] = 1e9f;
  }
  (void)sec;
}

}  // namespace airlane::test
