// Tables of episode metrics (mean ± std, median) for one or more controllers, as text and JSON:
// what `airlane eval`, `train --eval-episodes` and the Python module's evaluate() print.
#include "output/tables.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>

namespace airlane::output {

namespace {

struct Column {
  std::string name;
  std::function<double(const kernels::EpisodeRecord&)> get;
};

std::vector<Column> columns(const core::Sector& sec) {
  std::vector<Column> c = {
      {"goals", [](const auto& r) { return double(r.m.goals); }},
      {"conflicted aircraft", [](const auto& r) { return double(r.m.conflicted); }},
      {"LOS pairs", [](const auto& r) { return double(r.m.los_pairs); }},
      {"spawned", [](const auto& r) { return double(r.m.spawned); }},
      {"resolution rate", [](const auto& r) { return r.m.spawned ? double(r.m.goals) / r.m.spawned : 0.0; }},
      {"mean delay [s]", [](const auto& r) { return r.m.mean_delay_s(); }},
      // the cost of a flight: early and late apart, so being early never counts as a benefit by itself
      {"early [s]", [](const auto& r) { return r.m.mean_early_s(); }},
      {"late [s]", [](const auto& r) { return r.m.mean_late_s(); }},
      {"advisories / aircraft", [](const auto& r) { return r.m.mean_advisories(); }},
  };
  if (sec.any_fuel) c.push_back({"fuel / aircraft [kg]", [](const auto& r) { return r.m.mean_fuel_kg(); }});
  for (const auto& cp : sec.conflict_points) {
    int id = cp.id;
    c.push_back({"LOS pairs at " + cp.label, [id](const auto& r) { return double(r.los_per_cp[id]); }});
  }
  int along = int(sec.conflict_points.size());
  c.push_back({"LOS pairs in trail", [along](const auto& r) { return double(r.los_per_cp[along]); }});
  return c;
}

// over every flight of every episode: the 95th percentile of earliness and of lateness [s] of the
// aircraft that exited (nearest rank), NaN without flight records
struct Schedule {
  double early_p95 = NAN, late_p95 = NAN;
};
Schedule schedule_of(const ControllerResult& r) {
  std::vector<double> early, late;
  for (const auto& ep : r.episodes) {
    for (const kernels::Flight& f : ep.flights) {
      if (std::isnan(f.delay_s)) continue;
      early.push_back(std::max(0.0, -double(f.delay_s)));
      late.push_back(std::max(0.0, double(f.delay_s)));
    }
  }
  auto p95 = [](std::vector<double> v) {
    if (v.empty()) return double(NAN);
    std::size_t k = std::size_t(std::ceil(0.95 * double(v.size()))) - 1;
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
    return v[k];
  };
  return {p95(early), p95(late)};
}

}  // namespace

std::string episode_table(const core::Sector& sec, const std::vector<ControllerResult>& results) {
  std::string out;
  out += fmt::format("{:<22}", "metric");
  for (const auto& r : results)
    out += fmt::format(" | {:^30}", fmt::format("{} ({} episodes)", r.name, r.episodes.size()));
  // appends, not "\n" + std::string(...): GCC 12 reports a false -Wrestrict on that under ASan
  out += '\n';
  out.append(22, '-');
  for (std::size_t k = 0; k < results.size(); ++k) out.append("-+-").append(30, '-');
  out += '\n';
  for (const auto& col : columns(sec)) {
    out += fmt::format("{:<22}", col.name);
    for (const auto& r : results) {
      std::vector<double> v;
      for (const auto& ep : r.episodes) v.push_back(col.get(ep));
      auto s = core::summarize(col.name, v);
      out += fmt::format(" | {:>9.3f} ± {:<7.3f} med {:>7.2f}", s.mean, s.std, s.median);
    }
    out += "\n";
  }
  for (const char* which : {"early p95 [s]", "late p95 [s]"}) {
    out += fmt::format("{:<22}", which);
    for (const auto& r : results) {
      Schedule sch = schedule_of(r);
      double v = which[0] == 'e' ? sch.early_p95 : sch.late_p95;
      out += fmt::format(" | {:>9.3f} over aircraft{:>8}", v, "");
    }
    out += "\n";
  }
  bool shielded = false;
  for (const auto& r : results) shielded = shielded || r.shield_rate >= 0;
  if (shielded) {
    out += fmt::format("{:<22}", "shield interventions");
    for (const auto& r : results) {
      out += r.shield_rate >= 0 ? fmt::format(" | {:>9.5f} of decisions{:>7}", r.shield_rate, "")
                                : fmt::format(" | {:>30}", "-");
    }
    out += "\n";
  }
  return out;
}

std::string episode_json(const core::Sector& sec, const std::vector<ControllerResult>& results) {
  nlohmann::json doc;
  doc["scenario"] = sec.scenario.name;
  for (const auto& r : results) {
    nlohmann::json c;
    c["episodes"] = r.episodes.size();
    for (const auto& col : columns(sec)) {
      std::vector<double> v;
      for (const auto& ep : r.episodes) v.push_back(col.get(ep));
      auto s = core::summarize(col.name, v);
      c["metrics"][col.name] = {{"mean", s.mean}, {"std", s.std}, {"median", s.median}, {"min", s.min}, {"max", s.max}};
    }
    auto get = [&](const std::string& n) { return c["metrics"][n]; };
    c["mean_goals"] = get("goals")["mean"];
    c["std_goals"] = get("goals")["std"];
    c["median_goals"] = get("goals")["median"];
    c["mean_delay_s"] = get("mean delay [s]")["mean"];
    c["los_pairs"] = get("LOS pairs")["mean"];
    c["conflicted"] = get("conflicted aircraft")["mean"];
    c["resolution_rate"] = get("resolution rate")["mean"];
    Schedule sch = schedule_of(r);
    auto num = [](double v) { return std::isnan(v) ? nlohmann::json() : nlohmann::json(v); };
    c["schedule"] = {{"early_mean_s", get("early [s]")["mean"]},
                     {"late_mean_s", get("late [s]")["mean"]},
                     {"early_p95_s", num(sch.early_p95)},
                     {"late_p95_s", num(sch.late_p95)}};
    c["mean_advisories"] = get("advisories / aircraft")["mean"];
    c["mean_fuel_kg"] = sec.any_fuel ? get("fuel / aircraft [kg]")["mean"] : nlohmann::json();
    if (r.shield_rate >= 0) c["shield_intervention_rate"] = r.shield_rate;
    doc["controllers"][r.name] = c;
  }
  return doc.dump(2);
}

}  // namespace airlane::output
