#include <doctest/doctest.h>

#include "tests/helpers.hpp"

using namespace airlane;
using airlane::test::make_scenario;

namespace {

// two opposite parallel routes `offset` nm apart, the aircraft meeting head-on in the middle of a
// decision interval at maximum speed; returns the batch after one step
core::BatchState pass_each_other(core::Sector& sec, double offset, double substep_s, kernels::Impl impl) {
  core::Scenario sc = make_scenario({{{-50, 0}, {50, 0}}, {{50, offset}, {-50, offset}}});
  sc.substep_s = substep_s;
  sec = core::build_sector(sc);
  core::BatchState b;
  kernels::init_batch(b, sec, 1, 1);
  test::clear_traffic(b, sec);
  const double v = sec.tas_max_kt;
  const double half_gap = v / 3600 * 12;  // each flies this far in 12 s: they meet after 6 s
  int s0 = sec.routes[0].first_slot, s1 = sec.routes[1].first_slot;
  test::add_aircraft(b, sec, s0, 0, 50 - half_gap / 2, v);
  test::add_aircraft(b, sec, s1, 0, 50 - half_gap / 2, v);
  test::step_all(b, sec, 1, impl);
  return b;
}

}  // namespace

TEST_CASE("a pair that closes and opens within one decision interval is caught at the sub-step") {
  for (auto impl : {kernels::Impl::kScalar, kernels::Impl::kSimd}) {
    core::Sector sec;
    core::BatchState b = pass_each_other(sec, 2.9, 1.0, impl);
    int s0 = sec.routes[0].first_slot, s1 = sec.routes[1].first_slot;
    // at the end of the step they are apart again (> 3 nm) ...
    CHECK(b.closest[b.slot_index(s0, 0)] > 3.0f);
    // ... but at t = 6 s they were 2.9 nm apart
    CHECK(b.los_step[b.slot_index(s0, 0)] == 1.0f);
    CHECK(b.los_step[b.slot_index(s1, 0)] == 1.0f);
    CHECK(b.conflicted[b.slot_index(s0, 0)] == 1.0f);
    CHECK(b.current[0].los_pairs == 1);
    CHECK(b.current[0].conflicted == 2);
    // the authors' 12 s step misses it
    core::BatchState c = pass_each_other(sec, 2.9, 12.0, impl);
    CHECK(c.los_step[c.slot_index(s0, 0)] == 0.0f);
    CHECK(c.current[0].los_pairs == 0);
  }
}

TEST_CASE("exactly 3.000 nmi is not a loss of separation; 2.999 is") {
  for (double offset : {3.0, 2.999}) {
    for (auto impl : {kernels::Impl::kScalar, kernels::Impl::kSimd}) {
      core::Sector sec = core::build_sector(make_scenario({{{-50, 0}, {50, 0}}, {{-50, offset}, {50, offset}}}));
      // check every pair, even routes the geometry says can never meet
      sec.los_pairs.clear();
      for (int i = 0; i < sec.n_slot; ++i)
        for (int j = i + 1; j < sec.n_slot; ++j) sec.los_pairs.emplace_back(i, j);
      core::BatchState b;
      kernels::init_batch(b, sec, 1, 1);
      test::clear_traffic(b, sec);
      int s0 = sec.routes[0].first_slot, s1 = sec.routes[1].first_slot;
      test::add_aircraft(b, sec, s0, 0, 10, 400);
      test::add_aircraft(b, sec, s1, 0, 10, 400);
      for (int k = 0; k < 5; ++k) test::step_all(b, sec, 1, impl);
      CAPTURE(offset);
      CHECK(b.closest[b.slot_index(s0, 0)] == float(offset));
      CHECK(b.current[0].los_pairs == (offset < 3.0 ? 1 : 0));  // counted once, not once per sub-step
      CHECK(b.conflicted[b.slot_index(s0, 0)] == (offset < 3.0 ? 1.0f : 0.0f));
    }
  }
}

TEST_CASE("a lone aircraft is never in conflict with itself") {
  core::Sector sec = core::build_sector(make_scenario({{{-50, 0}, {50, 0}}}));
  core::BatchState b;
  kernels::init_batch(b, sec, 1, 1);
  for (int k = 0; k < 10; ++k) test::step_all(b, sec, 1);
  CHECK(b.current[0].los_pairs == 0);
  CHECK(b.conflicted[0] == 0.0f);
  CHECK(b.closest[0] == std::numeric_limits<float>::infinity());
  CHECK(b.reward[0] == 0.0f);
}

TEST_CASE("on_conflict = remove takes both aircraft out at once, each scored -1") {
  core::Sector sec;
  core::Scenario sc = make_scenario({{{-50, 0}, {50, 0}}, {{50, 2.9}, {-50, 2.9}}});
  sc.on_conflict = core::OnConflict::kRemove;
  sec = core::build_sector(sc);
  core::BatchState b;
  kernels::init_batch(b, sec, 1, 1);
  test::clear_traffic(b, sec);
  const double v = sec.tas_max_kt, half_gap = v / 3600 * 12;
  int s0 = sec.routes[0].first_slot, s1 = sec.routes[1].first_slot;
  test::add_aircraft(b, sec, s0, 0, 50 - half_gap / 2, v);
  test::add_aircraft(b, sec, s1, 0, 50 - half_gap / 2, v);
  test::step_all(b, sec, 1);
  for (int s : {s0, s1}) {
    std::size_t i = b.slot_index(s, 0);
    CHECK(b.departed[i] == 1.0f);
    CHECK(b.reward[i] == -1.0f);
    CHECK(b.dep_conflicted[i] == 1.0f);
    // removed at the first sub-step below 3 nm (before the 2.9 nm closest approach); the partner counts
    CHECK(b.closest[i] < 3.0f);
    CHECK(b.closest[i] > 2.9f);
    // the sector is empty with every aircraft spawned: the episode ended and reset in place
    CHECK(b.fresh[i] == 1.0f);
    CHECK(b.active[i] == 1.0f);
  }
  CHECK(b.episode_done[0] == 1);
  CHECK(b.episode[0] == 1);
  CHECK(b.finished[0].removed == 2);
  CHECK(b.finished[0].goals == 0);
  CHECK(b.finished[0].los_pairs == 1);
  CHECK(b.current[0].removed == 0);
  CHECK(b.n_active[0] == 2);
}
