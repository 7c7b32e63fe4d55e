// Tables of episode metrics (mean ± std, median) for one or more controllers, as text and JSON:
// what `airlane eval`, `train --eval-episodes` and the Python module's evaluate() print.
#include "tools/tables.hpp"

#include <fmt/format.h>

#include <functional>
#include <nlohmann/json.hpp>

namespace airlane::tools {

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
  };
  for (const auto& cp : sec.conflict_points) {
    int id = cp.id;
    c.push_back({"LOS pairs at " + cp.label, [id](const auto& r) { return double(r.los_per_cp[id]); }});
  }
  int along = int(sec.conflict_points.size());
  c.push_back({"LOS pairs in trail", [along](const auto& r) { return double(r.los_per_cp[along]); }});
  return c;
}

}  // namespace

std::string episode_table(const core::Sector& sec, const std::vector<ControllerResult>& results) {
  std::string out;
  out += fmt::format("{:<22}", "metric");
  for (const auto& r : results) out += fmt::format(" | {:^30}", fmt::format("{} ({} episodes)", r.name, r.episodes.size()));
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
  bool shielded = false;
  for (const auto& r : results) shielded = shielded || r.shield_rate >= 0;
  if (shielded) {
    out += fmt::format("{:<22}", "shield interventions");
    for (const auto& r : results) {
      out += r.shield_rate >= 0 ? fmt::format(" | {:>9.5f} of decisions{:>7}", r.shield_rate, "") : fmt::format(" | {:>30}", "-");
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
    if (r.shield_rate >= 0) c["shield_intervention_rate"] = r.shield_rate;
    doc["controllers"][r.name] = c;
  }
  return doc.dump(2);
}

}  // namespace airlane::tools
