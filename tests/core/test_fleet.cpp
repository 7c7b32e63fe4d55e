// the aircraft type table: the shipped data, the fuel fit, class-pair minima, scenario mixes and
// every bad input the issue lists (exit 2 naming the file and field)
#include <doctest/doctest.h>

#include <cmath>

#include "core/atmosphere.hpp"
#include "core/fleet.hpp"
#include "core/scenario.hpp"
#include "core/sector.hpp"
#include "tests/helpers.hpp"

using namespace airlane;
using test::error_of;

namespace {

// one route of a scenario with a mix, and extra top-level blocks
std::string with_mix(const std::string& mix, const std::string& extra = "") {
  return R"({)" + extra + R"("routes": [{"waypoints": [[0, 0], [50, 0]], "mix": )" + mix + "}]}";
}

}  // namespace

TEST_CASE("the shipped table: OpenAP jets with their fuel tables, a helicopter, a drone") {
  const core::Fleet& f = core::builtin_fleet();
  for (const char* t : {"A320", "B738", "E190", "A333", "B744", "H135", "MRD"}) REQUIRE(f.types.count(t));
  const core::AircraftType& a320 = f.types.at("A320");
  CHECK(a320.cas_min_kt == 130.24);  // ../shared/data/openap_fleet_FL250.csv
  CHECK(a320.cas_max_kt == 316.85);
  CHECK(a320.cls == "jet");
  REQUIRE(a320.fuel.known);
  // the table's first and last rows (openap_fuelflow_FL250.csv, 63840 kg)
  CHECK(a320.fuel.tas_kt.front() == 200);
  CHECK(a320.fuel.kg_s.front() == 0.97879);
  CHECK(a320.fuel.kg_s.back() == 0.8131);
  // the quartic fits every jet's table within 0.5 % (the kernels evaluate the fit)
  for (const char* t : {"A320", "B738", "E190", "A333", "B744"}) {
    const core::FuelModel& m = f.types.at(t).fuel;
    INFO(t);
    CHECK(m.max_rel_error < 0.005);
    for (std::size_t i = 0; i < m.tas_kt.size(); ++i)
      CHECK(m.flow(m.tas_kt[i]) == doctest::Approx(m.kg_s[i]).epsilon(0.005));
    // outside the table: the drag law of that side
    const double lo = m.tas_kt.front(), hi = m.tas_kt.back();
    CHECK(m.flow(hi * 1.1) == doctest::Approx(m.flow(hi) * 1.21));
    CHECK(m.flow(lo / 1.1) == doctest::Approx(m.flow(lo) * 1.21));
  }
  CHECK(f.types.at("B744").fuel.substitute);
  CHECK_FALSE(f.types.at("MRD").fuel.known);  // battery-electric: no fuel model
  CHECK(f.class_nm.at("jet") == 3.0);
  CHECK(f.class_nm.at("drone") == 0.1);
}

TEST_CASE("class pairs: the table's minimum, else the larger of the two") {
  core::Fleet f = core::builtin_fleet();
  CHECK(f.pair_minimum("drone", "drone") == 0.1);
  CHECK(f.pair_minimum("drone", "helicopter") == 0.3);
  CHECK(f.pair_minimum("helicopter", "drone") == 0.3);
  CHECK(f.pair_minimum("jet", "drone") == 3.0);
  core::Scenario s = core::parse_scenario(
      with_mix(
          R"({"MRD": 0.5, "H135": 0.5})",
          R"("class_pairs": [{"classes": ["helicopter", "drone"], "separation_nm": 0.2}], "separation_nm": 0.3, )"),
      "f.json");
  CHECK(s.fleet.pair_minimum("drone", "helicopter") == 0.2);
  core::Sector sec = core::build_sector(s);
  REQUIRE(sec.n_kind() == 2);
  CHECK(sec.mixed);
  const int drone = sec.kinds[0].type == "MRD" ? 0 : 1, heli = 1 - drone;
  CHECK(sec.pair_minimum_nm(drone, drone) == 0.1);
  CHECK(sec.pair_minimum_nm(heli, heli) == 0.3);
  CHECK(sec.pair_minimum_nm(drone, heli) == 0.2);
  CHECK(sec.pair_minimum_nm(heli, drone) == 0.2);
  CHECK(sec.max_separation_nm == 0.3);
  // distances in units of the pair's minimum: a drone pair at 0.1 nm reads as 0.3 nm
  CHECK(sec.pair_scale2[std::size_t(drone) * 2 + std::size_t(drone)] == doctest::Approx(9.0));
  // the kinds fly their types' envelopes at the level and start at their nominal cruise
  CHECK(sec.kinds[std::size_t(heli)].tas_init_kt == doctest::Approx(core::cas_to_tas_kt(135, 250)));
}

TEST_CASE("a one-type scenario keeps its own aircraft block (the paper's B744) and gains its fuel model") {
  core::Sector sec = core::build_sector(core::load_scenario("case1"));
  REQUIRE(sec.n_kind() == 1);
  CHECK_FALSE(sec.mixed);
  CHECK(sec.kinds[0].own);
  CHECK(sec.kinds[0].type == "B744");
  CHECK(sec.kinds[0].fuel_known);
  CHECK(sec.tas_min_kt == core::cas_to_tas_kt(140, 250));
  CHECK(sec.pair_minimum_nm(0, 0) == 3.0);
  CHECK(sec.dist_scale_nm == core::Sector::kDistScaleNm);  // observation scales as before
}

TEST_CASE("a mixed scenario survives scenario_to_json and parse") {
  for (const char* name : {"case1-mixed", "uam"}) {
    core::Scenario s = core::load_scenario(name);
    core::Scenario r = core::parse_scenario(core::scenario_to_json(s), "roundtrip");
    CHECK(core::scenario_to_json(r) == core::scenario_to_json(s));
    core::Sector a = core::build_sector(s), b = core::build_sector(r);
    CHECK(a.n_kind() == b.n_kind());
    CHECK(a.pair_sep_nm == b.pair_sep_nm);
    CHECK(a.route_kinds == b.route_kinds);
  }
}

TEST_CASE("bad fleets and mixes: exit 2 naming the file and field") {
  CHECK(error_of(with_mix(R"({"B999": 1})"))
            .rfind("f.json: routes[0].mix.B999: unknown type (expected one of: A320", 0) == 0);
  CHECK(error_of(with_mix(R"({"A320": 0.5, "B738": 0.4})")) ==
        "f.json: routes[0].mix: expected probabilities that sum to 1, got 0.9");
  CHECK(error_of(with_mix(R"({"A320": 0})")) == "f.json: routes[0].mix.A320: expected a number in (0, 1], got 0");
  CHECK(error_of(with_mix(R"({"X1": 1})", R"("types": {"X1": {"class": "jet", "cas_min_kt": 150}}, )")) ==
        "f.json: types.X1.cas_max_kt: missing: a new type must give class, cas_min_kt, cas_max_kt, cruise_cas_kt, "
        "accel_kt_s and fuel");
  CHECK(error_of(with_mix(R"({"A320": 1})", R"("types": {"A320": {"cas_min_kt": 320}}, )")) ==
        "f.json: types.A320.cas_max_kt: expected more than cas_min_kt (320), got 316.85");
  CHECK(error_of(with_mix(R"({"A320": 1})", R"("types": {"A320": {"class": "glider"}}, )")) ==
        "f.json: types.A320.class: unknown class \"glider\" (expected one of: drone, helicopter, jet)");
  CHECK(error_of(with_mix(R"({"A320": 1})", R"("class_pairs": [{"classes": ["jet", "drone"]}], )")) ==
        "f.json: class_pairs[0].separation_nm: missing: expected the pair's minimum [nm]");
  CHECK(
      error_of(with_mix(R"({"A320": 1})", R"("class_pairs": [{"classes": ["jet", "blimp"], "separation_nm": 1}], )")) ==
      "f.json: class_pairs[0].classes[1]: unknown class \"blimp\"");
  CHECK(error_of(with_mix(R"({"A320": 1})",
                          R"("types": {"A320": {"fuel": {"tas_kt": [200, 300], "kg_s": [0.9, -0.1]}}}, )")) ==
        "f.json: types.A320.fuel.kg_s[1]: expected a fuel flow >= 0 kg/s, got -0.1");
  CHECK(error_of(with_mix(R"({"A320": 1})",
                          R"("types": {"A320": {"fuel": {"tas_kt": [300, 200], "kg_s": [0.9, 0.8]}}}, )")) ==
        "f.json: types.A320.fuel.tas_kt[1]: expected ascending speeds, got 200 after 300");
  CHECK(error_of(with_mix(R"({"A320": 1})", R"("classes": {"jet": {}}, )")) ==
        "f.json: classes.jet.separation_nm: missing: expected the class's minimum [nm]");
  CHECK(error_of(with_mix(R"({"A320": 1})", R"("reward": {"closest_over": "neighbours"}, )")) == "");  // one kind
  CHECK(error_of(with_mix(R"({"A320": 0.5, "MRD": 0.5})", R"("reward": {"closest_over": "neighbours"}, )"))
            .find("reward.closest_over: expected \"all\" where pairs have minima other than separation_nm") !=
        std::string::npos);
  // jets of several types share the 3 nm minimum: nothing to rescale
  CHECK(error_of(with_mix(R"({"A320": 0.5, "B744": 0.5})", R"("reward": {"closest_over": "neighbours"}, )")) == "");
  // the wind limit follows the slowest type flown (the drone: 20 kt CAS)
  CHECK(error_of(with_mix(R"({"MRD": 1})", R"("flight_level": 10, "uncertainty": {"wind_max_kt": 30}, )"))
            .find("uncertainty.wind_max_kt: expected a wind below the slowest TAS") != std::string::npos);
}
