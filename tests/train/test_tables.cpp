// The paired difference to the rule that `airlane eval` prints: hand-computed means and intervals,
// episodes matched by (instance, episode) whatever their order, and no comparison where the
// episodes differ.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "core/scenario.hpp"
#include "core/sector.hpp"
#include "output/tables.hpp"

using namespace airlane;

namespace {

kernels::EpisodeRecord record(int env, int goals, int los_pairs, std::size_t n_cp, double fuel_per_aircraft = 0,
                              int advisories = 0) {
  kernels::EpisodeRecord r;
  r.env = env;
  r.m.spawned = 30;
  r.m.goals = goals;
  r.m.los_pairs = los_pairs;
  r.m.left = 30;
  r.m.advisories = advisories;
  r.m.fuel_n = 30;
  r.m.fuel_kg_sum = 30 * fuel_per_aircraft;
  r.los_per_cp.assign(n_cp + 1, 0);
  return r;
}

}  // namespace

TEST_CASE("paired difference to the rule: hand-computed mean and 95 % interval, episodes matched by key") {
  const core::Sector sec = core::build_sector(core::load_scenario("case1"));
  const std::size_t n_cp = sec.conflict_points.size();
  output::ControllerResult rule{"rule", {}}, learned{"learned (greedy)", {}};
  // the rule per instance 0..3: resolution 0.9, 1, 0.8, 1; LOS pairs 2, 0, 3, 0
  // fuel per aircraft 2000, 2010, 2020, 2000 kg; advisories per aircraft 0.2, 0.1, 0.3, 0
  const int rule_goals[] = {27, 30, 24, 30}, rule_los[] = {2, 0, 3, 0}, rule_adv[] = {6, 3, 9, 0};
  const double rule_fuel[] = {2000, 2010, 2020, 2000};
  for (int e = 0; e < 4; ++e)
    rule.episodes.push_back(record(e, rule_goals[e], rule_los[e], n_cp, rule_fuel[e], rule_adv[e]));
  // the policy in another order (as threads may finish them): resolution 1, 1, 0.9, 1; LOS 0, 0, 1, 0;
  // fuel 1990, 2010, 2000, 2005 kg; 0.1 advisories per aircraft
  const int goals[] = {30, 30, 27, 30}, los[] = {0, 0, 1, 0};
  const double fuel[] = {1990, 2010, 2000, 2005};
  for (int e = 3; e >= 0; --e) learned.episodes.push_back(record(e, goals[e], los[e], n_cp, fuel[e], 3));

  // resolution differences +0.1, 0, +0.1, 0: mean 0.05, sd sqrt(0.01 / 3), half 1.96 sd / 2
  auto res = output::paired_difference(learned, rule, [](const auto& r) { return double(r.m.goals) / r.m.spawned; });
  REQUIRE(res);
  CHECK(res->n == 4);
  CHECK(res->mean == doctest::Approx(0.05));
  CHECK(res->lo == doctest::Approx(0.05 - 1.96 * std::sqrt(0.01 / 3.0 / 4.0)));
  CHECK(res->hi == doctest::Approx(0.106580).epsilon(1e-5));
  // LOS differences -2, 0, -2, 0: mean -1, sd sqrt(4 / 3)
  auto lp = output::paired_difference(learned, rule, [](const auto& r) { return double(r.m.los_pairs); });
  REQUIRE(lp);
  CHECK(lp->mean == doctest::Approx(-1.0));
  CHECK(lp->lo == doctest::Approx(-2.131607).epsilon(1e-5));
  CHECK(lp->hi == doctest::Approx(0.131607).epsilon(1e-5));

  // fuel differences -10, 0, -20, +5 kg: mean -6.25, sd sqrt(368.75 / 3); advisories -0.1, 0, -0.2, +0.1
  auto fu = output::paired_difference(learned, rule, [](const auto& r) { return r.m.mean_fuel_kg(); });
  REQUIRE(fu);
  CHECK(fu->mean == doctest::Approx(-6.25));
  CHECK(fu->lo == doctest::Approx(-17.115043).epsilon(1e-6));
  CHECK(fu->hi == doctest::Approx(4.615043).epsilon(1e-6));

  // JSON: every controller but the rule has vs_rule, with the same figures
  REQUIRE(sec.any_fuel);
  output::ControllerResult hold{"hold", rule.episodes};
  auto doc = nlohmann::json::parse(output::episode_json(sec, {learned, rule, hold}));
  CHECK_FALSE(doc["controllers"]["rule"].contains("vs_rule"));
  const auto& v = doc["controllers"]["learned (greedy)"]["vs_rule"];
  CHECK(v["episodes"] == 4);
  CHECK(v["resolution_rate"]["mean"].get<double>() == doctest::Approx(0.05));
  CHECK(v["los_pairs"]["lo"].get<double>() == doctest::Approx(-2.131607).epsilon(1e-5));
  CHECK(v["fuel_kg"]["mean"].get<double>() == doctest::Approx(-6.25));
  CHECK(v["fuel_kg"]["hi"].get<double>() == doctest::Approx(4.615043).epsilon(1e-6));
  CHECK(v["advisories"]["mean"].get<double>() == doctest::Approx(-0.05));
  CHECK(v["advisories"]["lo"].get<double>() == doctest::Approx(-0.176517).epsilon(1e-5));
  CHECK(doc["controllers"]["hold"]["vs_rule"]["los_pairs"]["mean"].get<double>() == 0.0);
  // the text table has the paired rows (fuel: case1 flies a type with a model), with "-" under the rule
  const std::string table = output::episode_table(sec, {learned, rule});
  CHECK(table.find("resolution - rule") != std::string::npos);
  CHECK(table.find("+0.0500 [-0.0066, +0.1066]") != std::string::npos);
  CHECK(table.find("-1.0000 [-2.1316, +0.1316]") != std::string::npos);
  CHECK(table.find("fuel [kg] - rule") != std::string::npos);
  CHECK(table.find("-6.250 [-17.115, +4.615]") != std::string::npos);  // 3 decimals: 17 has two digits
  CHECK(table.find("-0.0500 [-0.1765, +0.0765]") != std::string::npos);
  // the quick-start case1 policy's fuel lead: 32 characters with four decimals, 26 with two
  CHECK(output::paired_cell({200, 340.186, 338.6378, 341.7343}) == "+340.19 [+338.64, +341.73]");
  CHECK(output::paired_cell({200, -0.5, -0.9, -0.1}) == "-0.5000 [-0.9000, -0.1000]");
  CHECK(output::paired_cell({200, 2.0e6, 1.0e6, 3.0e6}).size() <= 30);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  CHECK(output::paired_cell({200, nan, nan, nan}).size() <= 30);
  CHECK(output::paired_cell({200, 1.0, 0.0, inf}).size() <= 30);

  // not the same episodes: no comparison
  output::ControllerResult other = learned;
  other.episodes[0].env = 7;
  CHECK_FALSE(output::paired_difference(other, rule, [](const auto& r) { return double(r.m.goals); }));
  other.episodes.pop_back();
  CHECK_FALSE(output::paired_difference(other, rule, [](const auto& r) { return double(r.m.goals); }));
  CHECK(nlohmann::json::parse(output::episode_json(sec, {other, rule}))["controllers"]["learned (greedy)"].count(
            "vs_rule") == 0);
  output::ControllerResult one{"one", {rule.episodes[0]}}, rule1{"rule", {rule.episodes[0]}};
  CHECK_FALSE(output::paired_difference(one, rule1, [](const auto& r) { return double(r.m.goals); }));
}
