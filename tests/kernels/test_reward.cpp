#include <doctest/doctest.h>

#include <cmath>

#include "tests/helpers.hpp"

using namespace airlane;
using airlane::test::make_scenario;

TEST_CASE("reward at hand-computed distances (paper 3.1: alpha 0.1, beta 0.005)") {
  core::Sector sec = core::build_sector(make_scenario({{{0, 0}, {1, 0}}}));
  CHECK(kernels::reward_lane(sec.scenario, 2.9f) == -1.0f);
  CHECK(kernels::reward_lane(sec.scenario, 3.0f) == doctest::Approx(-0.1 + 0.005 * 3.0).epsilon(1e-6));    // -0.085
  CHECK(kernels::reward_lane(sec.scenario, 9.99f) == doctest::Approx(-0.1 + 0.005 * 9.99).epsilon(1e-5));  // -0.05005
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
    if (over == core::ClosestOver::kAll)
      CHECK(r < -0.05f);
    else
      CHECK(r == 0.0f);
  }
}

TEST_CASE("the delay term: each sub-step charges -w (dt - progress / initial speed), summing to -w x delay") {
  // one aircraft alone (no proximity term) on a 200 nm route, initial TAS 400 kt
  core::Scenario sc = make_scenario({{{0, 0}, {200, 0}}});
  sc.reward_delay_per_s = 0.01;
  core::Sector sec = core::build_sector(sc);
  for (auto impl : {kernels::Impl::kScalar, kernels::Impl::kSimd}) {
    core::BatchState b;
    kernels::init_batch(b, sec, 1, 1);
    test::clear_traffic(b, sec);
    int s0 = sec.routes[0].first_slot;
    std::size_t i = b.slot_index(s0, 0);
    test::add_aircraft(b, sec, s0, 0, 10, 400);
    // hold at the initial speed: no delay, reward 0 up to float rounding of the progress
    test::step_all(b, sec, 1, impl);
    CHECK(std::fabs(b.reward[i]) < 1e-5f);
    // fly 200 kt for a step: 12 s at half the initial speed is 6 s late: reward -0.06
    b.tas[i] = b.tas_cmd[i] = 200.0f;
    b.tas_init[i] = 400.0f;
    float along0 = b.along[i];
    test::step_all(b, sec, 1, impl);
    double late = 12.0 - (double(b.along[i]) - along0) * 3600.0 / 400.0;
    CHECK(late == doctest::Approx(6.0).epsilon(1e-4));
    CHECK(b.reward[i] == doctest::Approx(-0.01 * late).epsilon(1e-4));
    // 500 kt: 3 s early, reward +0.03
    b.tas[i] = b.tas_cmd[i] = 500.0f;
    test::step_all(b, sec, 1, impl);
    CHECK(b.reward[i] == doctest::Approx(0.03).epsilon(1e-3));
  }
}

TEST_CASE("the delay term over a whole flight sums to -w x the flight's delay metric") {
  core::Scenario sc = make_scenario({{{0, 0}, {60, 0}}});
  sc.reward_delay_per_s = 0.001;
  core::Sector sec = core::build_sector(sc);
  core::BatchState b;
  kernels::init_batch(b, sec, 1, 1);
  test::clear_traffic(b, sec);
  int s0 = sec.routes[0].first_slot;
  std::size_t i = b.slot_index(s0, 0);
  test::add_aircraft(b, sec, s0, 0, 0, float(sec.tas_init_kt));
  double sum = 0;
  bool done = false;
  for (int t = 0; t < 200 && !done; ++t) {
    test::step_all(b, sec, 0);  // slow to minimum cruise all the way
    if (b.acted[i] != 0.0f) sum += b.reward[i];
    done = b.episode_done[0] != 0;  // its exit ends the episode
  }
  REQUIRE(done);
  REQUIRE(b.finished[0].exited == 1);
  double delay = b.finished[0].mean_delay_s();
  CHECK(delay > 60);
  // the last sub-step's overshoot past the exit counts as progress: within one sub-step's flight
  CHECK(sum == doctest::Approx(-0.001 * delay).epsilon(0.02));
}

TEST_CASE("without the delay term the reward is the paper's, bitwise") {
  core::Scenario sc = make_scenario({{{-50, 0}, {50, 0}}, {{-50, 5}, {50, 5}}});
  core::Sector sec = core::build_sector(sc);
  core::BatchState b;
  kernels::init_batch(b, sec, 1, 1);
  test::clear_traffic(b, sec);
  test::add_aircraft(b, sec, sec.routes[0].first_slot, 0, 10, 300);
  test::add_aircraft(b, sec, sec.routes[1].first_slot, 0, 10, 300);
  test::step_all(b, sec, 0);
  CHECK(b.reward[b.slot_index(sec.routes[0].first_slot, 0)] == kernels::reward_lane(sec.scenario, 5.0f));
}
