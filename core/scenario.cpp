#include "core/scenario.hpp"

#include "core/atmosphere.hpp"
#include "core/io.hpp"
#include "core/json_reader.hpp"
#include "core/sector.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string_view>

namespace airlane::core {

const std::vector<std::pair<std::string_view, std::string_view>>& builtin_scenario_texts();

namespace {

bool observation_from(const std::string& name, Observation& o) {
  if (name == "paper")
    o = Observation::kPaper;
  else if (name == "timing")
    o = Observation::kTiming;
  else
    return false;
  return true;
}

using nlohmann::json;

Arrival read_arrival(const Reader& r, const json& v, const std::string& field) {
  if (!v.is_object()) r.fail(field, "expected an object {\"choice_s\": [...]} or {\"exponential_mean_s\": X}");
  r.only_keys(v, field, {"choice_s", "exponential_mean_s"});
  Arrival a;
  if (v.contains("choice_s") == v.contains("exponential_mean_s")) {
    r.fail(field, "expected exactly one of choice_s or exponential_mean_s");
  }
  if (v.contains("choice_s")) {
    const json& c = v["choice_s"];
    std::string f = field + ".choice_s";
    if (!c.is_array() || c.empty()) r.fail(f, "expected a non-empty array of gaps in seconds");
    a.kind = ArrivalKind::kChoice;
    a.choices_s.clear();
    for (std::size_t i = 0; i < c.size(); ++i) {
      a.choices_s.push_back(r.number(c[i], fmt::format("{}[{}]", f, i), 0, 1e6, true));
    }
  } else {
    a.kind = ArrivalKind::kExponential;
    a.mean_s = r.number(v["exponential_mean_s"], field + ".exponential_mean_s", 0, 1e6, true);
  }
  return a;
}

// a level: a number, or [lo, hi] drawn per episode
Level read_level(const Reader& r, const json& v, const std::string& field, double lo, double hi) {
  if (v.is_array()) {
    if (v.size() != 2) r.fail(field, "expected a number or [lo, hi]");
    Level l{r.number(v[0], field + "[0]", lo, hi), 0};
    l.hi = r.number(v[1], field + "[1]", l.lo, hi);
    return l;
  }
  double x = r.number(v, field, lo, hi);
  return {x, x};
}

json level_json(const Level& l) { return l.lo == l.hi ? json(l.lo) : json::array({l.lo, l.hi}); }

// the slowest TAS any aircraft of the scenario can fly [kt]
double slowest_tas_kt(const Scenario& s) {
  double cas = std::numeric_limits<double>::infinity();
  for (const Route& r : s.routes) {
    if (r.mix.empty()) cas = std::min(cas, s.cas_min_kt);
    for (const auto& [type, p] : r.mix) cas = std::min(cas, s.fleet.types.at(type).cas_min_kt);
  }
  if (s.routes.empty()) cas = s.cas_min_kt;
  return cas_to_tas_kt(cas, s.flight_level);
}

void read_uncertainty(const Reader& r, const json& u, Scenario& s) {
  const std::string f = "uncertainty";
  if (!u.is_object()) r.fail(f, "expected an object");
  r.only_keys(u, f,
              {"position_sigma_nm", "speed_sigma_kt", "bias", "own", "dropout", "response_s", "ignore", "uncooperative",
               "wind_max_kt", "wind_change_s"});
  Uncertainty& x = s.uncertainty;
  auto boolean = [&](const char* key, bool& out) {
    if (!u.contains(key)) return;
    if (!u[key].is_boolean()) r.fail(f + "." + key, fmt::format("expected true or false, got {}", u[key].dump()));
    out = u[key].get<bool>();
  };
  auto range = [&](const char* key, double hi, double& lo_out, double& hi_out) {
    if (!u.contains(key)) return;
    const json& v = u[key];
    std::string k = f + "." + key;
    if (v.is_number() && v.get<double>() >= 0) {  // a number x is [0, x]
      lo_out = 0;
      hi_out = r.number(v, k, 0, hi);
      return;
    }
    if (!v.is_array() || v.size() != 2) r.fail(k, "expected [lo, hi] in seconds (or x for [0, x])");
    lo_out = r.number(v[0], k + "[0]", 0, hi);
    if (v[1].is_number() && v[1].get<double>() < lo_out) {
      r.fail(k + "[1]", fmt::format("expected hi >= lo ({}), got {}", lo_out, v[1].get<double>()));
    }
    hi_out = r.number(v[1], k + "[1]", lo_out, hi);
  };
  if (u.contains("position_sigma_nm"))
    x.position_sigma_nm = read_level(r, u["position_sigma_nm"], f + ".position_sigma_nm", 0, 10);
  if (u.contains("speed_sigma_kt"))
    x.speed_sigma_kt = read_level(r, u["speed_sigma_kt"], f + ".speed_sigma_kt", 0, 100);
  boolean("bias", x.bias);
  boolean("own", x.own);
  if (u.contains("dropout")) x.dropout = read_level(r, u["dropout"], f + ".dropout", 0, 1);
  range("response_s", kMaxResponseS, x.response_lo_s, x.response_hi_s);
  if (u.contains("ignore")) x.ignore = read_level(r, u["ignore"], f + ".ignore", 0, 1);
  if (u.contains("uncooperative")) x.uncooperative = read_level(r, u["uncooperative"], f + ".uncooperative", 0, 1);
  if (u.contains("wind_max_kt")) {
    // below the slowest TAS, so that every ground speed stays positive
    double slowest = slowest_tas_kt(s);
    std::string k = f + ".wind_max_kt";
    const json& v = u["wind_max_kt"];
    for (const json& w : v.is_array() ? v : json::array({v})) {
      if (w.is_number() && w.get<double>() >= slowest) {
        r.fail(k, fmt::format("expected a wind below the slowest TAS ({:.1f} kt at FL{:.0f}), got {}", slowest,
                              s.flight_level, w.get<double>()));
      }
    }
    x.wind_max_kt = read_level(r, v, k, 0, slowest);
  }
  range("wind_change_s", 1e6, x.wind_change_lo_s, x.wind_change_hi_s);
}

// {"A320": 0.5, ...}: known types, probabilities in (0, 1] summing to 1
std::vector<std::pair<std::string, double>> read_mix(const Reader& r, const json& v, const std::string& field,
                                                     const Fleet& fleet) {
  if (!v.is_object() || v.empty()) r.fail(field, "expected an object {\"TYPE\": probability, ...}");
  std::vector<std::pair<std::string, double>> mix;
  double sum = 0;
  for (auto it = v.begin(); it != v.end(); ++it) {
    std::string f = field + "." + it.key();
    if (!fleet.types.count(it.key())) {
      std::string list;
      for (const auto& [k, t] : fleet.types) list += (list.empty() ? "" : ", ") + k;
      r.fail(f, fmt::format("unknown type (expected one of: {}, or a type the scenario's \"types\" adds)", list));
    }
    double p = r.number(*it, f, 0, 1, true);
    mix.emplace_back(it.key(), p);
    sum += p;
  }
  if (std::fabs(sum - 1.0) > 1e-6) r.fail(field, fmt::format("expected probabilities that sum to 1, got {}", sum));
  return mix;
}

Scenario read_scenario(const Reader& r, const json& doc) {
  if (!doc.is_object()) r.fail("(top level)", "expected a JSON object");
  r.only_keys(doc, "",
              {"name",
               "description",
               "flight_level",
               "aircraft",
               "initial_cas_kt",
               "initial_cas_range_kt",
               "aircraft_per_episode",
               "separation_nm",
               "decision_interval_s",
               "substep_s",
               "on_conflict",
               "neighbours",
               "observation",
               "observe_envelope",
               "reward",
               "uncertainty",
               "routes",
               "types",
               "classes",
               "class_pairs"});
  Scenario s;
  s.source = r.source();
  if (doc.contains("name")) s.name = r.string(doc["name"], "name");
  if (doc.contains("description")) r.string(doc["description"], "description");
  if (doc.contains("flight_level")) s.flight_level = r.number(doc["flight_level"], "flight_level", 0, 360);
  if (doc.contains("aircraft")) {
    const json& a = doc["aircraft"];
    if (!a.is_object()) r.fail("aircraft", "expected an object");
    r.only_keys(a, "aircraft", {"type", "cas_min_kt", "cas_max_kt", "accel_kt_s"});
    if (a.contains("type")) s.aircraft_type = r.string(a["type"], "aircraft.type");
    if (a.contains("cas_min_kt")) s.cas_min_kt = r.number(a["cas_min_kt"], "aircraft.cas_min_kt", 0, 1000, true);
    if (a.contains("cas_max_kt")) s.cas_max_kt = r.number(a["cas_max_kt"], "aircraft.cas_max_kt", 0, 1000, true);
    if (a.contains("accel_kt_s")) s.accel_kt_s = r.number(a["accel_kt_s"], "aircraft.accel_kt_s", 0, 100, true);
    if (s.cas_min_kt >= s.cas_max_kt) {
      r.fail("aircraft.cas_max_kt",
             fmt::format("expected more than cas_min_kt ({}), got {}", s.cas_min_kt, s.cas_max_kt));
    }
  }
  if (doc.contains("initial_cas_kt") && doc.contains("initial_cas_range_kt")) {
    r.fail("initial_cas_range_kt", "expected either initial_cas_kt or initial_cas_range_kt, not both");
  }
  if (doc.contains("initial_cas_kt")) {
    s.initial_cas_kt = r.number(doc["initial_cas_kt"], "initial_cas_kt", s.cas_min_kt, s.cas_max_kt);
    s.initial_cas_lo_kt = s.initial_cas_hi_kt = s.initial_cas_kt;
  }
  if (doc.contains("initial_cas_range_kt")) {
    const json& v = doc["initial_cas_range_kt"];
    if (!v.is_array() || v.size() != 2) r.fail("initial_cas_range_kt", "expected [lo, hi] in kt");
    s.initial_cas_uniform = true;
    s.initial_cas_lo_kt = r.number(v[0], "initial_cas_range_kt[0]", s.cas_min_kt, s.cas_max_kt);
    s.initial_cas_hi_kt = r.number(v[1], "initial_cas_range_kt[1]", s.initial_cas_lo_kt, s.cas_max_kt);
    s.initial_cas_kt = 0.5 * (s.initial_cas_lo_kt + s.initial_cas_hi_kt);
  }
  if (doc.contains("aircraft_per_episode")) {
    s.aircraft_per_episode = r.integer(doc["aircraft_per_episode"], "aircraft_per_episode", 1, 100000);
  }
  if (doc.contains("separation_nm")) s.separation_nm = r.number(doc["separation_nm"], "separation_nm", 0, 100, true);
  if (doc.contains("decision_interval_s")) {
    s.decision_interval_s = r.number(doc["decision_interval_s"], "decision_interval_s", 0, 3600, true);
  }
  if (doc.contains("substep_s")) s.substep_s = r.number(doc["substep_s"], "substep_s", 0, 3600, true);
  double ratio = s.decision_interval_s / s.substep_s;
  if (std::fabs(ratio - std::round(ratio)) > 1e-9 || ratio < 1) {
    r.fail("substep_s", fmt::format("expected a divisor of decision_interval_s ({} s), got {} s", s.decision_interval_s,
                                    s.substep_s));
  }
  if (ratio > 3600) {  // found by fuzz_scenario: 1e-300 s passed and n_sub overflowed
    r.fail("substep_s", fmt::format("expected at most 3600 sub-steps per decision, got {} s / {} s",
                                    s.decision_interval_s, s.substep_s));
  }
  if (doc.contains("on_conflict")) {
    std::string v = r.string(doc["on_conflict"], "on_conflict");
    if (v == "continue")
      s.on_conflict = OnConflict::kContinue;
    else if (v == "remove")
      s.on_conflict = OnConflict::kRemove;
    else
      r.fail("on_conflict", "expected \"continue\" or \"remove\", got \"" + v + "\"");
  }
  if (doc.contains("neighbours")) s.neighbours = r.integer(doc["neighbours"], "neighbours", 1, Sector::kMaxNeighbours);
  if (doc.contains("observation")) {
    std::string v = r.string(doc["observation"], "observation");
    if (!observation_from(v, s.observation))
      r.fail("observation", "expected \"paper\" or \"timing\", got \"" + v + "\"");
  }
  if (doc.contains("observe_envelope")) {
    if (!doc["observe_envelope"].is_boolean())
      r.fail("observe_envelope", "expected true or false, got " + doc["observe_envelope"].dump());
    s.observe_envelope = doc["observe_envelope"].get<bool>();
  }
  if (doc.contains("reward")) {
    const json& w = doc["reward"];
    if (!w.is_object()) r.fail("reward", "expected an object");
    r.only_keys(w, "reward",
                {"alpha", "beta", "los_nm", "outer_nm", "closest_over", "delay_per_s", "fuel_per_kg",
                 "fuel_excess_per_kg", "per_advisory"});
    if (w.contains("fuel_per_kg")) s.reward_fuel_per_kg = r.number(w["fuel_per_kg"], "reward.fuel_per_kg", 0, 10);
    if (w.contains("fuel_excess_per_kg"))
      s.reward_fuel_excess_per_kg = r.number(w["fuel_excess_per_kg"], "reward.fuel_excess_per_kg", 0, 10);
    if (w.contains("per_advisory")) s.reward_per_advisory = r.number(w["per_advisory"], "reward.per_advisory", 0, 10);
    if (w.contains("delay_per_s")) s.reward_delay_per_s = r.number(w["delay_per_s"], "reward.delay_per_s", 0, 1);
    if (w.contains("alpha")) s.reward_alpha = r.number(w["alpha"], "reward.alpha", 0, 100);
    if (w.contains("beta")) s.reward_beta = r.number(w["beta"], "reward.beta", 0, 100);
    if (w.contains("los_nm")) s.reward_los_nm = r.number(w["los_nm"], "reward.los_nm", 0, 1000);
    if (w.contains("outer_nm")) s.reward_outer_nm = r.number(w["outer_nm"], "reward.outer_nm", s.reward_los_nm, 1000);
    if (w.contains("closest_over")) {
      std::string v = r.string(w["closest_over"], "reward.closest_over");
      if (v == "all")
        s.closest_over = ClosestOver::kAll;
      else if (v == "neighbours")
        s.closest_over = ClosestOver::kNeighbours;
      else
        r.fail("reward.closest_over", "expected \"all\" or \"neighbours\", got \"" + v + "\"");
    }
  }
  read_fleet(r, doc, s.fleet);
  if (!doc.contains("routes")) r.fail("routes", "missing: expected an array of routes");
  const json& routes = doc["routes"];
  if (!routes.is_array() || routes.empty()) r.fail("routes", "expected a non-empty array of routes");
  if (routes.size() > 64) r.fail("routes", fmt::format("expected at most 64 routes, got {}", routes.size()));
  std::set<std::string> names;
  for (std::size_t i = 0; i < routes.size(); ++i) {
    std::string f = fmt::format("routes[{}]", i);
    const json& rt = routes[i];
    if (!rt.is_object()) r.fail(f, "expected an object with name, waypoints, arrival");
    r.only_keys(rt, f, {"name", "waypoints", "arrival", "mix"});
    Route route;
    route.name = rt.contains("name") ? r.string(rt["name"], f + ".name") : fmt::format("R{}", i + 1);
    if (!names.insert(route.name).second)
      r.fail(f + ".name", "expected a unique route name, got \"" + route.name + "\" twice");
    if (!rt.contains("waypoints"))
      r.fail(f + ".waypoints", "missing: expected [[x_nm, y_nm], ...] with at least 2 points");
    const json& wps = rt["waypoints"];
    if (!wps.is_array() || wps.size() < 2)
      r.fail(f + ".waypoints", "expected [[x_nm, y_nm], ...] with at least 2 points");
    for (std::size_t k = 0; k < wps.size(); ++k) {
      std::string fw = fmt::format("{}.waypoints[{}]", f, k);
      if (!wps[k].is_array() || wps[k].size() != 2) r.fail(fw, "expected [x_nm, y_nm]");
      Point p{r.number(wps[k][0], fw + "[0]", -1e4, 1e4), r.number(wps[k][1], fw + "[1]", -1e4, 1e4)};
      if (!route.waypoints.empty() &&
          std::hypot(p.x_nm - route.waypoints.back().x_nm, p.y_nm - route.waypoints.back().y_nm) < 1e-3) {
        r.fail(fw, "expected a waypoint distinct from the previous one (zero-length leg)");
      }
      route.waypoints.push_back(p);
    }
    if (rt.contains("arrival")) route.arrival = read_arrival(r, rt["arrival"], f + ".arrival");
    if (rt.contains("mix")) route.mix = read_mix(r, rt["mix"], f + ".mix", s.fleet);
    s.routes.push_back(std::move(route));
  }
  // after the routes: the wind limit depends on the slowest type flown
  if (doc.contains("uncertainty")) read_uncertainty(r, doc["uncertainty"], s);
  return s;
}

}  // namespace

Scenario parse_scenario(const std::string& json_text, const std::string& source) {
  Reader r(source);
  return read_scenario(r, parse_json(json_text, source));
}

bool Scenario::mixed() const {
  for (const Route& r : routes)
    if (!r.mix.empty()) return true;
  return false;
}

Scenario load_scenario_file(const std::string& path) { return parse_scenario(read_file(path), path); }

std::vector<std::string> builtin_scenario_names() {
  std::vector<std::string> names;
  for (const auto& [name, text] : builtin_scenario_texts()) names.emplace_back(name);
  return names;
}

Scenario load_scenario(const std::string& name_or_path) {
  for (const auto& [name, text] : builtin_scenario_texts()) {
    if (name == name_or_path) return parse_scenario(std::string(text), "builtin:" + std::string(name));
  }
  if (name_or_path.find('/') == std::string::npos && name_or_path.find(".json") == std::string::npos) {
    std::string list;
    for (const auto& n : builtin_scenario_names()) list += (list.empty() ? "" : ", ") + n;
    throw InputError(fmt::format("{}: not a built-in scenario ({}) nor a .json file", name_or_path, list));
  }
  return load_scenario_file(name_or_path);
}

std::string scenario_to_json(const Scenario& s) {
  json doc;
  doc["name"] = s.name;
  doc["flight_level"] = s.flight_level;
  doc["aircraft"] = {{"type", s.aircraft_type},
                     {"cas_min_kt", s.cas_min_kt},
                     {"cas_max_kt", s.cas_max_kt},
                     {"accel_kt_s", s.accel_kt_s}};
  if (s.initial_cas_uniform)
    doc["initial_cas_range_kt"] = {s.initial_cas_lo_kt, s.initial_cas_hi_kt};
  else
    doc["initial_cas_kt"] = s.initial_cas_kt;
  doc["aircraft_per_episode"] = s.aircraft_per_episode;
  doc["separation_nm"] = s.separation_nm;
  doc["decision_interval_s"] = s.decision_interval_s;
  doc["substep_s"] = s.substep_s;
  doc["on_conflict"] = s.on_conflict == OnConflict::kRemove ? "remove" : "continue";
  doc["neighbours"] = s.neighbours;
  if (s.observation != Observation::kPaper) doc["observation"] = observation_name(s.observation);
  if (s.observe_envelope) doc["observe_envelope"] = true;
  doc["reward"] = {{"alpha", s.reward_alpha},
                   {"beta", s.reward_beta},
                   {"los_nm", s.reward_los_nm},
                   {"outer_nm", s.reward_outer_nm},
                   {"closest_over", s.closest_over == ClosestOver::kAll ? "all" : "neighbours"}};
  if (s.reward_delay_per_s != 0) doc["reward"]["delay_per_s"] = s.reward_delay_per_s;
  if (s.reward_fuel_per_kg != 0) doc["reward"]["fuel_per_kg"] = s.reward_fuel_per_kg;
  if (s.reward_fuel_excess_per_kg != 0) doc["reward"]["fuel_excess_per_kg"] = s.reward_fuel_excess_per_kg;
  if (s.reward_per_advisory != 0) doc["reward"]["per_advisory"] = s.reward_per_advisory;
  if (s.uncertainty.any()) doc["uncertainty"] = json::parse(uncertainty_to_json(s.uncertainty));
  json routes = json::array();
  for (const auto& r : s.routes) {
    json wps = json::array();
    for (const auto& p : r.waypoints) wps.push_back({p.x_nm, p.y_nm});
    json arr = r.arrival.kind == ArrivalKind::kChoice ? json{{"choice_s", r.arrival.choices_s}}
                                                      : json{{"exponential_mean_s", r.arrival.mean_s}};
    json route = {{"name", r.name}, {"waypoints", wps}, {"arrival", arr}};
    if (!r.mix.empty()) {
      json mix = json::object();
      for (const auto& [type, p] : r.mix) mix[type] = p;
      route["mix"] = mix;
    }
    routes.push_back(route);
  }
  doc["routes"] = routes;
  if (s.mixed()) {  // the types flown, so that the file stands alone
    std::vector<std::string> names;
    for (const auto& r : s.routes)
      for (const auto& [type, p] : r.mix)
        if (std::find(names.begin(), names.end(), type) == names.end()) names.push_back(type);
    json blocks = fleet_to_json(s.fleet, names);
    for (auto it = blocks.begin(); it != blocks.end(); ++it) doc[it.key()] = it.value();
  }
  return doc.dump(2);
}

Scenario patch_scenario(const Scenario& s, const json& patch, const std::string& source) {
  if (!patch.is_object()) throw InputError(source + ": expected a JSON object, got " + patch.dump());
  if (patch.empty()) return s;
  json doc = json::parse(scenario_to_json(s));
  doc.merge_patch(patch);
  return parse_scenario(doc.dump(), source + " (over " + s.name + ")");
}

std::string uncertainty_to_json(const Uncertainty& u) {
  json j;
  j["position_sigma_nm"] = level_json(u.position_sigma_nm);
  j["speed_sigma_kt"] = level_json(u.speed_sigma_kt);
  j["bias"] = u.bias;
  j["own"] = u.own;
  j["dropout"] = level_json(u.dropout);
  j["response_s"] = {u.response_lo_s, u.response_hi_s};
  j["ignore"] = level_json(u.ignore);
  j["uncooperative"] = level_json(u.uncooperative);
  j["wind_max_kt"] = level_json(u.wind_max_kt);
  if (u.wind_change_hi_s >= 0) j["wind_change_s"] = {u.wind_change_lo_s, u.wind_change_hi_s};
  return j.dump();
}

namespace {

// the named levels (docs/model.md, "Uncertainty")
const char* named_level(const std::string& name) {
  if (name == "exact") return "{}";
  if (name == "realistic") {
    return R"({"position_sigma_nm": 0.25, "speed_sigma_kt": 5, "response_s": [6, 18], "ignore": 0.05,
               "uncooperative": 0.05, "wind_max_kt": 50})";
  }
  return nullptr;
}

}  // namespace

Scenario patch_uncertainty(Scenario s, const std::string& json_or_name, const std::string& source) {
  const char* named = named_level(json_or_name);
  bool is_json = json_or_name.find('{') != std::string::npos;
  if (!named && !is_json) {
    throw InputError(fmt::format("{}: expected a JSON object or a named level (exact, realistic), got \"{}\"", source,
                                 json_or_name));
  }
  json patch = parse_json(named ? std::string(named) : json_or_name, source);
  if (!patch.is_object()) throw InputError(source + ": expected a JSON object");
  json merged = named ? json::object() : json::parse(uncertainty_to_json(s.uncertainty));
  for (auto it = patch.begin(); it != patch.end(); ++it) merged[it.key()] = it.value();
  s.uncertainty = Uncertainty{};
  Reader r(source);
  read_uncertainty(r, merged, s);
  return s;
}

Scenario set_uncertainty(Scenario s, const std::string& key, const std::string& value, const std::string& source) {
  json v;
  if (value == "true" || value == "false") {
    v = value == "true";
  } else {
    // "lo:hi" is a range, anything else a number
    std::size_t colon = value.find(':');
    auto num = [&](const std::string& t) -> json {
      std::size_t used = 0;
      double x = 0;
      try {
        x = std::stod(t, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != t.size()) {
        throw InputError(
            fmt::format("{}: uncertainty.{}: expected a number, lo:hi or true/false, got \"{}\"", source, key, value));
      }
      return x;
    };
    v = colon == std::string::npos ? num(value)
                                   : json::array({num(value.substr(0, colon)), num(value.substr(colon + 1))});
  }
  json patch = {{key, v}};
  return patch_uncertainty(std::move(s), patch.dump(), source);
}

Scenario scale_arrivals(Scenario s, double scale) {
  if (!(scale > 0) || !std::isfinite(scale))
    throw InputError(fmt::format("arrival scale: expected > 0, got {}", scale));
  for (auto& r : s.routes) {
    for (auto& g : r.arrival.choices_s) g *= scale;
    r.arrival.mean_s *= scale;
  }
  return s;
}

std::vector<double> parse_arrival_scales(const std::string& text, const std::string& what) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string cell;
  while (std::getline(ss, cell, ',')) {
    std::size_t used = 0;
    double x = 0;
    try {
      x = std::stod(cell, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != cell.size() || !(x > 0) || x > 100) {
      throw InputError(fmt::format("{}: expected comma-separated numbers in (0, 100], got \"{}\"", what, cell));
    }
    v.push_back(x);
  }
  if (v.empty()) throw InputError(what + ": expected at least one scale");
  std::sort(v.begin(), v.end(), std::greater<>());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

Observation parse_observation(const std::string& name, const std::string& field) {
  Observation o{};
  if (!observation_from(name, o)) throw InputError(field + ": expected paper or timing, got \"" + name + "\"");
  return o;
}

const char* observation_name(Observation o) { return o == Observation::kTiming ? "timing" : "paper"; }

double arrivals_per_hour(const Scenario& s) {
  double rate = 0;
  for (const auto& r : s.routes) {
    double mean = r.arrival.mean_s;
    if (r.arrival.kind == ArrivalKind::kChoice) {
      mean = 0;
      for (double g : r.arrival.choices_s) mean += g;
      mean /= double(r.arrival.choices_s.size());
    }
    rate += 3600.0 / mean;
  }
  return rate;
}

}  // namespace airlane::core
