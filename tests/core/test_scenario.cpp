// every class of bad scenario input gets its own message: file, field, what was expected
#include <doctest/doctest.h>

#include <string>

#include "core/scenario.hpp"
#include "core/sector.hpp"
#include "tests/helpers.hpp"

using namespace airlane::core;
using airlane::test::error_of;

namespace {

const std::string kGood = R"({
  "name": "t",
  "routes": [{"name": "A", "waypoints": [[0, 0], [10, 0]], "arrival": {"choice_s": [240]}}]
})";

std::string with_routes(const std::string& routes) { return R"({"routes": )" + routes + "}"; }

}  // namespace

TEST_CASE("a good file and every built-in scenario parse") {
  CHECK(error_of(kGood) == "");
  for (const auto& name : builtin_scenario_names()) {
    CAPTURE(name);
    Scenario s = load_scenario(name);
    CHECK(s.name == name);
    // the JSON writer round-trips
    Scenario t = parse_scenario(scenario_to_json(s), "roundtrip");
    CHECK(t.routes.size() == s.routes.size());
    CHECK(t.aircraft_per_episode == s.aircraft_per_episode);
    CHECK(t.observation == Observation::kPaper);
  }
  // the timing observation round-trips; the paper's is the default and is not written
  Scenario timing = load_scenario("case1");
  CHECK(scenario_to_json(timing).find("observation") == std::string::npos);
  timing.observation = Observation::kTiming;
  CHECK(parse_scenario(scenario_to_json(timing), "roundtrip").observation == Observation::kTiming);
  // the shipped file and the built-in are the same scenario
  CHECK(load_scenario(std::string(AIRLANE_SOURCE_DIR) + "/scenarios/case1.json").routes.size() == 3);
}

TEST_CASE("syntax errors carry the parser's line and column") {
  std::string e = error_of("{\n  \"name\": \"x\",\n  \"routes\": [\n}");
  CHECK(e.find("f.json: ") == 0);
  CHECK(e.find("line 4") != std::string::npos);
}

TEST_CASE("a number beyond double's range is bad input with its line (found by fuzz_scenario)") {
  CHECK(error_of("{\n  \"name\": \"x\",\n  \"flight_level\": 1e999\n}") ==
        "f.json: line 3: number out of range: 1e999 (expected a finite double)");
}

TEST_CASE("sub-steps per decision are bounded (found by fuzz_scenario)") {
  CHECK(error_of(R"({"substep_s": 1e-300, "routes": [{"waypoints": [[0, 0], [10, 0]]}]})") ==
        "f.json: substep_s: expected at most 3600 sub-steps per decision, got 12 s / 1e-300 s");
}

TEST_CASE("field errors name the field and what was expected") {
  CHECK(error_of("[1, 2]") == "f.json: (top level): expected a JSON object");
  CHECK(error_of("{}") == "f.json: routes: missing: expected an array of routes");
  CHECK(error_of(with_routes("[]")) == "f.json: routes: expected a non-empty array of routes");
  CHECK(error_of(R"({"routez": []})").find("f.json: routez: unknown field (expected one of:") == 0);
  CHECK(error_of(with_routes(R"([{"waypoints": [[0, 0]]}])")) ==
        "f.json: routes[0].waypoints: expected [[x_nm, y_nm], ...] with at least 2 points");
  CHECK(error_of(with_routes(R"([{"waypoints": [[0, 0], [1]]}])")) ==
        "f.json: routes[0].waypoints[1]: expected [x_nm, y_nm]");
  CHECK(error_of(with_routes(R"([{"waypoints": [[0, 0], ["a", 1]]}])")) ==
        "f.json: routes[0].waypoints[1][0]: expected a number, got string");
  CHECK(error_of(with_routes(R"([{"waypoints": [[0, 0], [0, 0]]}])")) ==
        "f.json: routes[0].waypoints[1]: expected a waypoint distinct from the previous one (zero-length leg)");
  CHECK(error_of(with_routes(
            R"([{"name": "A", "waypoints": [[0, 0], [1, 0]]}, {"name": "A", "waypoints": [[0, 5], [1, 5]]}])")) ==
        "f.json: routes[1].name: expected a unique route name, got \"A\" twice");
  CHECK(error_of(with_routes(R"([{"waypoints": [[0, 0], [1, 0]], "arrival": {}}])")) ==
        "f.json: routes[0].arrival: expected exactly one of choice_s or exponential_mean_s");
  CHECK(error_of(with_routes(R"([{"waypoints": [[0, 0], [1, 0]], "arrival": {"choice_s": [240, -1]}}])")) ==
        "f.json: routes[0].arrival.choice_s[1]: expected a number in (0, 1000000], got -1");
  CHECK(error_of(with_routes(R"([{"waypoints": [[0, 0], [1, 0]], "arrival": {"exponential_mean_s": "x"}}])")) ==
        "f.json: routes[0].arrival.exponential_mean_s: expected a number, got string");
  CHECK(error_of(R"({"aircraft_per_episode": 2.5, "routes": [{"waypoints": [[0, 0], [1, 0]]}]})") ==
        "f.json: aircraft_per_episode: expected an integer, got 2.5");
  CHECK(error_of(R"({"aircraft_per_episode": 0, "routes": [{"waypoints": [[0, 0], [1, 0]]}]})") ==
        "f.json: aircraft_per_episode: expected an integer in [1, 100000], got 0");
  CHECK(error_of(R"({"separation_nm": 0, "routes": [{"waypoints": [[0, 0], [1, 0]]}]})") ==
        "f.json: separation_nm: expected a number in (0, 100], got 0");
  CHECK(error_of(R"({"substep_s": 5, "routes": [{"waypoints": [[0, 0], [1, 0]]}]})") ==
        "f.json: substep_s: expected a divisor of decision_interval_s (12 s), got 5 s");
  CHECK(error_of(
            R"({"aircraft": {"cas_min_kt": 300, "cas_max_kt": 200}, "routes": [{"waypoints": [[0, 0], [1, 0]]}]})") ==
        "f.json: aircraft.cas_max_kt: expected more than cas_min_kt (300), got 200");
  CHECK(error_of(R"({"initial_cas_kt": 400, "routes": [{"waypoints": [[0, 0], [1, 0]]}]})") ==
        "f.json: initial_cas_kt: expected a number in [140, 349], got 400");
  CHECK(error_of(R"({"on_conflict": "explode", "routes": [{"waypoints": [[0, 0], [1, 0]]}]})") ==
        "f.json: on_conflict: expected \"continue\" or \"remove\", got \"explode\"");
  CHECK(error_of(R"({"reward": {"closest_over": "some"}, "routes": [{"waypoints": [[0, 0], [1, 0]]}]})") ==
        "f.json: reward.closest_over: expected \"all\" or \"neighbours\", got \"some\"");
  CHECK(error_of(R"({"neighbours": 17, "routes": [{"waypoints": [[0, 0], [1, 0]]}]})") ==
        "f.json: neighbours: expected an integer in [1, 16], got 17");
  CHECK(error_of(R"({"observation": "eta", "routes": [{"waypoints": [[0, 0], [1, 0]]}]})") ==
        "f.json: observation: expected \"paper\" or \"timing\", got \"eta\"");
  CHECK(error_of(R"({"observe_envelope": 1, "routes": [{"waypoints": [[0, 0], [1, 0]]}]})") ==
        "f.json: observe_envelope: expected true or false, got 1");
}

TEST_CASE("geometry the model cannot fly is refused with the routes named") {
  CHECK(error_of(with_routes(
            R"([{"name": "A", "waypoints": [[0, 0], [10, 0]]}, {"name": "B", "waypoints": [[10, 0], [0, 0]]}])")) ==
        "f.json: routes A and B: share a leg in opposite directions (head-on on one path), which this model cannot "
        "separate; expected crossing or merging routes");
  CHECK(
      error_of(
          with_routes(
              R"([{"name": "A", "waypoints": [[-10, 5], [0, 0], [10, 0], [20, 5]]}, {"name": "B", "waypoints": [[-10, -5], [0, 0], [10, 0], [20, -5]]}])"))
          .find("routes A and B: share a stretch and then split again") != std::string::npos);
}

TEST_CASE("missing files and unknown names") {
  // a file that cannot be opened is an I/O failure (exit 1), with the OS error
  try {
    load_scenario("/nonexistent/x.json");
    FAIL("no error");
  } catch (const IoError& e) {
    CHECK(std::string(e.what()) == "/nonexistent/x.json: cannot open (No such file or directory)");
  }
  try {
    load_scenario("case9");
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("case9: not a built-in scenario (case1, case2") == 0);
  }
}
