// Tables of episode metrics (mean ± std, median) for one or more controllers, as text and JSON:
// what `airlane eval`, `train --eval-episodes` and the Python module's evaluate() print.
#include "output/tables.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <utility>

namespace airlane::output {

namespace {

double resolution_of(const kernels::EpisodeRecord& r) { return r.m.spawned ? double(r.m.goals) / r.m.spawned : 0.0; }
double los_pairs_of(const kernels::EpisodeRecord& r) { return double(r.m.los_pairs); }
double advisories_of(const kernels::EpisodeRecord& r) { return r.m.mean_advisories(); }
double fuel_of(const kernels::EpisodeRecord& r) { return r.m.mean_fuel_kg(); }

// the metrics compared with the rule episode by episode: label in the text table, key in the JSON
struct Paired {
  const char* label;
  const char* key;
  double (*get)(const kernels::EpisodeRecord&);
};
std::vector<Paired> paired_metrics(const core::Sector& sec) {
  std::vector<Paired> p = {{"resolution - rule", "resolution_rate", resolution_of},
                           {"LOS pairs - rule", "los_pairs", los_pairs_of},
                           {"advisories - rule", "advisories", advisories_of}};
  if (sec.any_fuel) p.push_back({"fuel [kg] - rule", "fuel_kg", fuel_of});
  return p;
}

struct Column {
  std::string name;
  std::function<double(const kernels::EpisodeRecord&)> get;
};

std::vector<Column> columns(const core::Sector& sec) {
  std::vector<Column> c = {
      {"goals", [](const auto& r) { return double(r.m.goals); }},
      {"conflicted aircraft", [](const auto& r) { return double(r.m.conflicted); }},
      {"LOS pairs", los_pairs_of},
      {"spawned", [](const auto& r) { return double(r.m.spawned); }},
      {"resolution rate", resolution_of},
      {"mean delay [s]", [](const auto& r) { return r.m.mean_delay_s(); }},
      // the cost of a flight: early and late apart, so being early never counts as a benefit by itself
      {"early [s]", [](const auto& r) { return r.m.mean_early_s(); }},
      {"late [s]", [](const auto& r) { return r.m.mean_late_s(); }},
      {"advisories / aircraft", advisories_of},
  };
  if (sec.any_fuel) c.push_back({"fuel / aircraft [kg]", fuel_of});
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

const ControllerResult* rule_of(const std::vector<ControllerResult>& results) {
  for (const auto& r : results)
    if (r.name == "rule") return &r;
  return nullptr;
}

}  // namespace

std::optional<PairedDiff> paired_difference(const ControllerResult& c, const ControllerResult& rule,
                                            const std::function<double(const kernels::EpisodeRecord&)>& metric) {
  if (c.episodes.size() != rule.episodes.size() || c.episodes.size() < 2) return std::nullopt;
  std::map<std::pair<int, int>, double> base;
  for (const auto& ep : rule.episodes) base[{ep.env, ep.episode}] = metric(ep);
  if (base.size() != rule.episodes.size()) return std::nullopt;
  std::vector<double> d;
  for (const auto& ep : c.episodes) {
    auto it = base.find({ep.env, ep.episode});
    if (it == base.end()) return std::nullopt;
    d.push_back(metric(ep) - it->second);
  }
  const double n = double(d.size());
  double mean = 0, ss = 0;
  for (double v : d) mean += v;
  mean /= n;
  for (double v : d) ss += (v - mean) * (v - mean);
  const double half = 1.96 * std::sqrt(ss / (n - 1.0) / n);
  return PairedDiff{int(d.size()), mean, mean - half, mean + half};
}

// four decimals below 10 and one fewer per digit before the point, so a difference of hundreds
// of kg still fits the column
std::string paired_cell(const PairedDiff& p) {
  const double big = std::max({std::fabs(p.mean), std::fabs(p.lo), std::fabs(p.hi)});
  const int digits = std::isfinite(big) && big >= 1.0 ? int(std::floor(std::log10(big))) : 0;  // NaN: 4 decimals
  const int decimals = std::clamp(4 - digits, 0, 4);
  return fmt::format("{:+.{}f} [{:+.{}f}, {:+.{}f}]", p.mean, decimals, p.lo, decimals, p.hi, decimals);
}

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
  if (const ControllerResult* rule = rule_of(results)) {
    for (const Paired& m : paired_metrics(sec)) {
      out += fmt::format("{:<22}", m.label);
      for (const auto& r : results) {
        auto p = &r == rule ? std::nullopt : paired_difference(r, *rule, m.get);
        out += fmt::format(" | {:>30}", p ? paired_cell(*p) : "-");
      }
      out += "\n";
    }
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
  const ControllerResult* rule = rule_of(results);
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
    // pairing depends on the episodes only: every metric pairs, or none does
    if (rule && rule != &r && paired_difference(r, *rule, resolution_of)) {
      nlohmann::json& vs = c["vs_rule"];
      for (const Paired& m : paired_metrics(sec)) {
        PairedDiff p = *paired_difference(r, *rule, m.get);
        vs["episodes"] = p.n;
        vs[m.key] = {{"mean", p.mean}, {"lo", p.lo}, {"hi", p.hi}};
      }
    }
    doc["controllers"][r.name] = c;
  }
  return doc.dump(2);
}

}  // namespace airlane::output
