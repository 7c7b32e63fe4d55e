#include <doctest/doctest.h>

#include <cmath>

#include "core/scenario.hpp"
#include "core/sector.hpp"
#include "kernels/rules.hpp"

using namespace airlane::core;

TEST_CASE("case1: two intersections at the documented coordinates (REFERENCE.md 3)") {
  Sector s = build_sector(load_scenario("case1"));
  REQUIRE(s.conflict_points.size() == 2);
  const ConflictPoint& i1 = s.conflict_points[0];
  const ConflictPoint& i2 = s.conflict_points[1];
  CHECK(i1.label == "I1");
  CHECK(!i1.merge);
  CHECK(i1.route_a == 0);
  CHECK(i1.route_b == 2);
  CHECK(i1.x_nm == doctest::Approx(0));
  CHECK(i1.y_nm == doctest::Approx(0));
  CHECK(i1.along_a_nm == doctest::Approx(56));
  CHECK(i1.along_b_nm == doctest::Approx(40));
  CHECK(i2.label == "I2");
  CHECK(i2.route_a == 1);
  CHECK(i2.route_b == 2);
  CHECK(i2.x_nm == doctest::Approx(0));
  CHECK(i2.y_nm == doctest::Approx(35));
  CHECK(i2.along_a_nm == doctest::Approx(56));
  CHECK(i2.along_b_nm == doctest::Approx(75));
  CHECK(s.routes[0].length_nm == doctest::Approx(112));
  CHECK(s.routes[2].length_nm == doctest::Approx(115));
  // R1 and R2 are 35 nm apart and can never meet; R3 meets both
  CHECK(!s.rule(0, 1).can_meet);
  CHECK(s.rule(0, 2).can_meet);
  CHECK(s.rule(2, 1).cross_along_own_nm.at(0) == doctest::Approx(75));
  CHECK(s.rule(2, 1).cross_along_other_nm.at(0) == doctest::Approx(56));
  // route R3 sees I1 then I2
  CHECK(s.routes[2].cp_along_nm == std::vector<double>{40, 75});
}

TEST_CASE("case2: one merge point at 58.31 nm along each route") {
  Sector s = build_sector(load_scenario("case2"));
  REQUIRE(s.conflict_points.size() == 1);
  const ConflictPoint& m = s.conflict_points[0];
  CHECK(m.merge);
  CHECK(m.label == "M1");
  CHECK(m.x_nm == doctest::Approx(0));
  CHECK(m.y_nm == doctest::Approx(0));
  CHECK(m.along_a_nm == doctest::Approx(std::hypot(50, 30)));
  CHECK(m.along_a_nm == doctest::Approx(58.31).epsilon(1e-4));
  CHECK(m.along_b_nm == doctest::Approx(58.31).epsilon(1e-4));
  CHECK(s.rule(0, 1).always);
  CHECK(s.routes[0].length_nm == doctest::Approx(std::hypot(50, 30) + 60));
}

TEST_CASE("case3: four routes, crossings and a merge on a shared exit leg") {
  Sector s = build_sector(load_scenario("case3"));
  int merges = 0;
  for (const auto& c : s.conflict_points) merges += c.merge;
  CHECK(merges == 1);
  CHECK(s.conflict_points.size() >= 4);
  // R1 and R2 merge at (0, 0); R3 crosses the shared leg at (20, 0) for both
  bool found = false;
  for (const auto& c : s.conflict_points) {
    if (c.merge) {
      CHECK(c.x_nm == doctest::Approx(0));
      CHECK(c.y_nm == doctest::Approx(0));
      CHECK(c.along_a_nm == doctest::Approx(60));
      found = true;
    }
  }
  CHECK(found);
}

TEST_CASE("positions follow the route legs") {
  Sector s = build_sector(load_scenario("case2"));
  Point p = airlane::kernels::position(s, 0, 0);
  CHECK(p.x_nm == doctest::Approx(-50));
  CHECK(p.y_nm == doctest::Approx(30));
  Point m = airlane::kernels::position(s, 0, std::hypot(50, 30));
  CHECK(m.x_nm == doctest::Approx(0));
  CHECK(m.y_nm == doctest::Approx(0).epsilon(1e-9));
  Point q = airlane::kernels::position(s, 1, std::hypot(50, 30) + 10);
  CHECK(q.x_nm == doctest::Approx(10));
  CHECK(q.y_nm == doctest::Approx(0).epsilon(1e-9));
}

TEST_CASE("slot layout: each route holds its slowest transit over its shortest gap, plus rounding") {
  Sector s = build_sector(load_scenario("case1"));
  // R3: 115 nm at 207.245 kt is 1997.6 s; / 240 s = 8.3 -> 8 + 2
  CHECK(s.routes[2].n_slot == 10);
  CHECK(s.n_slot == 30);
  for (int k = 0; k < s.n_slot; ++k) CHECK(s.slot_route[k] == k / 10);
  CHECK(s.n_obs == 6 + 8 * 3);
}
