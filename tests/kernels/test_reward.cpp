#include <doctest/doctest.h>

#include "tests/helpers.hpp"

using namespace airlane;
using airlane::test::make_scenario;

TEST_CASE("reward at hand-computed distances (paper 3.1: alpha 0.1, beta 0.005)") {
  core::Sector sec = core::build_sector(make_scenario({{{0, 0}, {1, 0}}}));
  CHECK(kernels::reward_lane(sec.scenario, 2.9f) == -1.0f);
  CHECK(kernels::reward_lane(sec.scenario, 3.0f) == doctest::Approx(-0.1 + 0.005 * 3.0).epsilon(1e-6));   // -0.085
  CHECK(kernels::reward_lane(sec.scenario, 9.99f) == doctest::Approx(-0.1 + 0.005 * 9.99).epsilon(1e-5)); // -0.05005
  CHECK(kernels::reward_lane(sec.scenario, 10.0f) == 0.0f);
  CHECK(kernels::reward_lane(sec.scenario, 50.0f) == 0.0f);
}

TEST_CASE("the step's reward uses the closest aircraft at the end of the step") {
  for (double d : {2.9, 3.0, 9.99, 10.0}) {
    for (auto impl : {kernels::Impl::kScalar, kernels::Impl::kSimd}) {
      core::Sector sec = core::build_sector(make_scenario({{{-50, 0}, {50, 0}}, {{-50, d}, {50, d}}}));
      core::BatchState b;
      kernels::init_batch(b, sec, 1, 1);
      test::clear_traffic(b, sec);
      int s0 = sec.routes[0].first_slot, s1 = sec.routes[1].first_slot;
      test::add_aircraft(b, sec, s0, 0, 10, 400);
      test::add_aircraft(b, sec, s1, 0, 10, 400);
      test::step_all(b, sec, 1, impl);
      CAPTURE(d);
      float dd = float(double(float(d)));
      float want = dd < 3.0f ? -1.0f : (dd < 10.0f ? -0.1f + 0.005f * dd : 0.0f);
      CHECK(b.reward[b.slot_index(s0, 0)] == want);
      CHECK(b.reward[b.slot_index(s1, 0)] == want);
    }
  }
}

TEST_CASE("closest_over = neighbours scores only the filtered aircraft (the authors' code)") {
  // R1 east at y = 0, R3 north at x = 0; the R3 aircraft is past the crossing, 5 nm from R1's aircraft
  core::Scenario sc = make_scenario({{{-50, 0}, {50, 0}}, {{0, -50}, {0, 50}}});
  for (auto over : {core::ClosestOver::kAll, core::ClosestOver::kNeighbours}) {
    sc.closest_over = over;
    core::Sector sec = core::build_sector(sc);
    core::BatchState b;
    kernels::init_batch(b, sec, 1, 1);
    test::clear_traffic(b, sec);
    int s0 = sec.routes[0].first_slot, s1 = sec.routes[1].first_slot;
    test::add_aircraft(b, sec, s0, 0, 45, 300);  // (-5, 0)
    test::add_aircraft(b, sec, s1, 0, 51, 300);  // (0, 1): past the crossing at 50
    test::step_all(b, sec, 1);
    float r = b.reward[b.slot_index(s0, 0)];
    if (over == core::ClosestOver::kAll) CHECK(r < -0.05f);
    else CHECK(r == 0.0f);
  }
}
