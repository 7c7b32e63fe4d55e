// Extreme but valid scenarios (issue 14's list): one route; five routes with 50 aircraft;
// separation 0.5 and 10 nm; decision interval 1 s and 60 s. Each goes through the validator, runs
// whole episodes without a crash, keeps its books (every aircraft spawned leaves, goals never exceed
// exits, delays finite) and the vectorized step equals the scalar one.
#include <doctest/doctest.h>

#include <cmath>

#include "kernels/control.hpp"
#include "kernels/runner.hpp"
#include "tests/helpers.hpp"

using namespace airlane;

namespace {

// through the file format and its validator, as a user's file would go
core::Scenario validated(const core::Scenario& s) { return core::parse_scenario(core::scenario_to_json(s), s.name); }

void run_and_check(const core::Scenario& s) {
  INFO(s.name);
  core::Sector sec = core::build_sector(validated(s));
  kernels::BaselineController ctl(kernels::Baseline::kRandom);
  kernels::RunOptions ro;
  ro.envs = 8;
  ro.episodes = 1;
  ro.seed = 17;
  auto eps = kernels::run_episodes(sec, ctl, ro);
  REQUIRE(eps.size() == 8);
  for (const auto& r : eps) {
    CHECK(r.m.spawned == s.aircraft_per_episode);
    CHECK(r.m.exited + r.m.removed == r.m.spawned);
    CHECK(r.m.goals <= r.m.exited);
    CHECK(r.m.conflicted <= r.m.spawned);
    CHECK(r.m.spawn_delayed == 0);
    CHECK(std::isfinite(r.m.mean_delay_s()));
  }
  // scalar == SIMD over the same steps
  core::BatchState a, b;
  kernels::init_batch(a, sec, 8, 3);
  kernels::init_batch(b, sec, 8, 3);
  core::AlignedVec<int32_t> act(a.n_lanes(), 1);
  for (int t = 0; t < 200; ++t) {
    kernels::random_actions(a, sec, act.data());
    kernels::step(a, sec, act.data(), kernels::Impl::kScalar, 1);
    kernels::step(b, sec, act.data(), kernels::Impl::kSimd, 2);
    REQUIRE(core::first_difference(a, b) == "");
  }
}

}  // namespace

TEST_CASE("one route") {
  core::Scenario s = core::load_scenario("case2");
  s.routes.resize(1);
  s.name = "one-route";
  run_and_check(s);
}

TEST_CASE("five routes, 50 aircraft, six crossings") {
  core::Scenario s = core::load_scenario("case1");
  s.name = "five-routes";
  s.routes.clear();
  auto route = [&](const char* name, core::Point a, core::Point b) {
    core::Route r;
    r.name = name;
    r.waypoints = {a, b};
    s.routes.push_back(r);
  };
  route("E1", {-60, 0}, {60, 0});
  route("E2", {-60, 20}, {60, 20});
  route("E3", {-60, 40}, {60, 40});
  route("N1", {-20, -40}, {-20, 80});
  route("N2", {20, -40}, {20, 80});
  s.aircraft_per_episode = 50;
  CHECK(core::build_sector(validated(s)).conflict_points.size() == 6);
  run_and_check(s);
}

TEST_CASE("separation minimum 0.5 nm and 10 nm") {
  for (double sep : {0.5, 10.0}) {
    core::Scenario s = core::load_scenario("case1");
    s.name = sep < 1 ? "sep-0.5" : "sep-10";
    s.separation_nm = sep;
    run_and_check(s);
  }
}

TEST_CASE("decision interval 1 s and 60 s") {
  for (double dt : {1.0, 60.0}) {
    core::Scenario s = core::load_scenario("case1");
    s.name = dt < 2 ? "dt-1" : "dt-60";
    s.decision_interval_s = dt;
    run_and_check(s);
  }
}
