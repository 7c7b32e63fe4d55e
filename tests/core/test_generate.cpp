// the sector family: every draw is a valid scenario inside the family, the family's parts all occur,
// one seed gives one sector, and impossible families are refused naming the field
#include <doctest/doctest.h>

#include <cmath>
#include <set>

#include "core/generate.hpp"
#include "core/sector.hpp"

using namespace airlane::core;

TEST_CASE("1,000 generated sectors: valid, inside the family, and the family's parts all occur") {
  Family fam;
  std::set<int> route_counts;
  int merges = 0, crossings = 0, crossing_after_merge = 0, exponential = 0, choice = 0;
  for (uint64_t seed = 0; seed < 1000; ++seed) {
    CAPTURE(seed);
    Scenario s = generate_scenario(fam, seed);
    // the file a user gets back passes the same validator as `scenario check`
    Scenario t = parse_scenario(scenario_to_json(s), "generated.json");
    Sector sec = build_sector(t);
    REQUIRE(family_violation(fam, t) == "");
    CHECK(t.aircraft_per_episode >= 20);
    CHECK(t.aircraft_per_episode <= 50);
    route_counts.insert(sec.n_route());
    for (const auto& c : sec.conflict_points) {
      merges += c.merge;
      crossings += !c.merge;
      if (c.merge) continue;
      // a crossing of a stretch that two routes share after merging
      for (const auto& m : sec.conflict_points) {
        if (!m.merge) continue;
        int shared =
            (c.route_a == m.route_a || c.route_a == m.route_b) + (c.route_b == m.route_a || c.route_b == m.route_b);
        if (shared == 1 && std::hypot(c.x_nm - m.x_nm, c.y_nm - m.y_nm) > 1e-3) {
          int r = (c.route_a == m.route_a || c.route_a == m.route_b) ? c.route_a : c.route_b;
          double at = r == c.route_a ? c.along_a_nm : c.along_b_nm;
          double merge_at = r == m.route_a ? m.along_a_nm : m.along_b_nm;
          crossing_after_merge += at > merge_at;
        }
      }
    }
    for (const auto& r : t.routes) {
      if (r.arrival.kind == ArrivalKind::kExponential) {
        ++exponential;
        CHECK(r.arrival.mean_s >= 150);
        CHECK(r.arrival.mean_s <= 400);
      } else {
        ++choice;
        REQUIRE(r.arrival.choices_s.size() == 3);
        CHECK(r.arrival.choices_s[0] >= 120);
        CHECK(r.arrival.choices_s[0] <= 300);
        CHECK(r.arrival.choices_s[1] == r.arrival.choices_s[0] + 60);
        CHECK(r.arrival.choices_s[2] == r.arrival.choices_s[0] + 120);
      }
    }
  }
  CHECK(route_counts == std::set<int>{2, 3, 4, 5});
  CHECK(merges > 100);
  CHECK(crossings > 500);
  CHECK(crossing_after_merge > 20);
  CHECK(exponential > 300);
  CHECK(choice > 300);
}

TEST_CASE("one seed, one sector; another seed, another sector") {
  Family fam;
  CHECK(scenario_to_json(generate_scenario(fam, 42)) == scenario_to_json(generate_scenario(fam, 42)));
  CHECK(scenario_to_json(generate_scenario(fam, 42)) != scenario_to_json(generate_scenario(fam, 43)));
}

TEST_CASE("the built-in sectors are checked against the family like any other") {
  Family fam;
  CHECK(family_violation(fam, load_scenario("case1")) == "");
  CHECK(family_violation(fam, load_scenario("case2")) == "");
  // case3's third crossing is 16 nm from the start of R2
  CHECK(family_violation(fam, load_scenario("case3")) == "I3 16.0 nm from the start of R2");
  Family strict = fam;
  strict.crossing_angle_deg = {95, 150};
  CHECK(family_violation(strict, load_scenario("case1")).find("crossing I1 at 90.0 degrees") != std::string::npos);
}

TEST_CASE("bad family files name the field") {
  auto err = [](const std::string& text) {
    try {
      Family f = parse_family(text, "fam.json");
      generate_scenario(f, 1);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(err(R"({"routes": [2, 5]})") == "");
  CHECK(err(R"({"routs": [2, 5]})").find("fam.json: routs: unknown field") == 0);
  CHECK(err(R"({"routes": [5, 2]})") == "fam.json: routes: expected lo <= hi, got [5, 2]");
  CHECK(err(R"({"routes": [2.5, 3]})") == "fam.json: routes: expected whole numbers");
  CHECK(err(R"({"length_nm": [300, 400]})").find("fam.json: length_nm: expected routes that fit the 150 nm box") == 0);
  CHECK(err(R"({"min_cp_from_start_nm": 200})").find("fam.json: min_cp_from_start_nm: expected at most") == 0);
  CHECK(err(R"({"merge_probability": 2})") == "fam.json: merge_probability: expected a number in [0, 1], got 2");
  // possible on paper, impossible in practice: five routes whose conflict points are 100 nm apart
  CHECK(err(R"({"routes": [5, 5], "min_cp_spacing_nm": 100, "max_attempts": 200})")
            .find("family: no sector of seed 1 met the constraints in 200 draws") == 0);
}
