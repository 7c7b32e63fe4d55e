#include "core/fleet.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string_view>

#include "core/io.hpp"

namespace airlane::core {

std::string_view builtin_fleet_text();  // generated from data/aircraft_types.json

namespace {

using json = nlohmann::json;

// least squares in double (Eigen's column-pivoting QR), degree min(4, points - 1)
void fit(FuelModel& f) {
  const int n = int(f.tas_kt.size());
  const int degree = std::min(4, n - 1);
  f.lo = f.tas_kt.front();
  f.hi = f.tas_kt.back();
  f.center = 0.5 * (f.lo + f.hi);
  f.scale = std::max(1.0, 0.5 * (f.hi - f.lo));
  Eigen::MatrixXd a(n, degree + 1);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) {
    double x = (f.tas_kt[i] - f.center) / f.scale, p = 1;
    for (int k = 0; k <= degree; ++k, p *= x) a(i, k) = p;
    y(i) = f.kg_s[i];
  }
  Eigen::VectorXd c = a.colPivHouseholderQr().solve(y);
  f.c.fill(0.0);
  for (int k = 0; k <= degree; ++k) f.c[std::size_t(k)] = c(k);
  f.max_rel_error = 0;
  for (int i = 0; i < n; ++i) {
    double err = std::fabs(f.flow(f.tas_kt[i]) - f.kg_s[i]) / std::max(f.kg_s[i], 1e-9);
    f.max_rel_error = std::max(f.max_rel_error, err);
  }
}

void read_fuel(const Reader& r, const json& v, const std::string& field, FuelModel& f) {
  if (v.is_null()) {
    f = FuelModel{};
    return;
  }
  if (!v.is_object()) r.fail(field, "expected an object {\"tas_kt\": [...], \"kg_s\": [...]} or null (no model)");
  r.only_keys(v, field, {"source", "mass_kg", "tas_kt", "kg_s", "substitute"});
  f = FuelModel{};
  f.known = true;
  if (v.contains("source")) f.source = r.string(v["source"], field + ".source");
  if (v.contains("mass_kg")) f.mass_kg = r.number(v["mass_kg"], field + ".mass_kg", 0, 1e7);
  if (v.contains("substitute")) {
    if (!v["substitute"].is_boolean()) r.fail(field + ".substitute", "expected true or false");
    f.substitute = v["substitute"].get<bool>();
  }
  for (const char* key : {"tas_kt", "kg_s"}) {
    if (!v.contains(key)) r.fail(field + "." + key, "missing: expected an array of numbers");
    const json& a = v[key];
    if (!a.is_array() || a.size() < 2) r.fail(field + "." + key, "expected an array of at least 2 numbers");
  }
  const json &ta = v["tas_kt"], &ka = v["kg_s"];
  if (ta.size() != ka.size()) {
    r.fail(field + ".kg_s", fmt::format("expected as many values as tas_kt ({}), got {}", ta.size(), ka.size()));
  }
  for (std::size_t i = 0; i < ta.size(); ++i) {
    double t = r.number(ta[i], fmt::format("{}.tas_kt[{}]", field, i), 0, 2000, true);
    if (!f.tas_kt.empty() && t <= f.tas_kt.back()) {
      r.fail(fmt::format("{}.tas_kt[{}]", field, i),
             fmt::format("expected ascending speeds, got {} after {}", t, f.tas_kt.back()));
    }
    f.tas_kt.push_back(t);
    const json& k = ka[i];
    if (k.is_number() && k.get<double>() < 0) {
      r.fail(fmt::format("{}.kg_s[{}]", field, i),
             fmt::format("expected a fuel flow >= 0 kg/s, got {}", k.get<double>()));
    }
    f.kg_s.push_back(r.number(k, fmt::format("{}.kg_s[{}]", field, i), 0, 100));
  }
  fit(f);
}

}  // namespace

double FuelModel::flow(double tas) const {
  if (!known) return 0;
  double x = (std::clamp(tas, lo, hi) - center) / scale;
  double r = (std::max(tas, hi) * lo) / (hi * std::min(tas, lo));
  return (c[0] + x * (c[1] + x * (c[2] + x * (c[3] + x * c[4])))) * (r * r);
}

double Fleet::pair_minimum(const std::string& a, const std::string& b) const {
  auto it = pair_nm.find(a <= b ? std::make_pair(a, b) : std::make_pair(b, a));
  if (it != pair_nm.end()) return it->second;
  return std::max(class_nm.at(a), class_nm.at(b));
}

void read_fleet(const Reader& r, const json& doc, Fleet& fleet) {
  if (doc.contains("classes")) {
    const json& c = doc["classes"];
    if (!c.is_object()) r.fail("classes", "expected an object {\"NAME\": {\"separation_nm\": X}, ...}");
    for (auto it = c.begin(); it != c.end(); ++it) {
      std::string f = "classes." + it.key();
      if (!it->is_object()) r.fail(f, "expected an object {\"separation_nm\": X}");
      r.only_keys(*it, f, {"separation_nm"});
      if (!it->contains("separation_nm")) r.fail(f + ".separation_nm", "missing: expected the class's minimum [nm]");
      fleet.class_nm[it.key()] = r.number((*it)["separation_nm"], f + ".separation_nm", 0, 100, true);
    }
  }
  if (doc.contains("class_pairs")) {
    const json& p = doc["class_pairs"];
    if (!p.is_array()) r.fail("class_pairs", "expected an array of {\"classes\": [A, B], \"separation_nm\": X}");
    for (std::size_t i = 0; i < p.size(); ++i) {
      std::string f = fmt::format("class_pairs[{}]", i);
      if (!p[i].is_object()) r.fail(f, "expected an object {\"classes\": [A, B], \"separation_nm\": X}");
      r.only_keys(p[i], f, {"classes", "separation_nm"});
      const json& names = p[i].contains("classes") ? p[i]["classes"] : json();
      if (!names.is_array() || names.size() != 2) r.fail(f + ".classes", "expected two class names [A, B]");
      std::string a = r.string(names[0], f + ".classes[0]"), b = r.string(names[1], f + ".classes[1]");
      for (const auto& [k, n] : {std::pair{0, a}, std::pair{1, b}}) {
        if (!fleet.class_nm.count(n)) r.fail(fmt::format("{}.classes[{}]", f, k), "unknown class \"" + n + "\"");
      }
      if (!p[i].contains("separation_nm")) r.fail(f + ".separation_nm", "missing: expected the pair's minimum [nm]");
      fleet.pair_nm[a <= b ? std::make_pair(a, b) : std::make_pair(b, a)] =
          r.number(p[i]["separation_nm"], f + ".separation_nm", 0, 100, true);
    }
  }
  if (!doc.contains("types")) return;
  const json& t = doc["types"];
  if (!t.is_object()) r.fail("types", "expected an object {\"NAME\": {...}, ...}");
  for (auto it = t.begin(); it != t.end(); ++it) {
    const std::string f = "types." + it.key();
    const json& v = *it;
    if (!v.is_object()) r.fail(f, "expected an object");
    r.only_keys(v, f,
                {"class", "category", "source", "cas_min_kt", "cas_max_kt", "cruise_cas_kt", "accel_kt_s", "fuel"});
    auto found = fleet.types.find(it.key());
    const bool is_new = found == fleet.types.end();
    AircraftType a = is_new ? AircraftType{} : found->second;
    a.name = it.key();
    if (is_new) {
      for (const char* key : {"class", "cas_min_kt", "cas_max_kt", "cruise_cas_kt", "accel_kt_s", "fuel"}) {
        if (!v.contains(key))
          r.fail(f + "." + key,
                 "missing: a new type must give class, cas_min_kt, cas_max_kt, cruise_cas_kt, accel_kt_s and fuel");
      }
    }
    if (v.contains("class")) a.cls = r.string(v["class"], f + ".class");
    if (!fleet.class_nm.count(a.cls)) {
      std::string list;
      for (const auto& [k, m] : fleet.class_nm) list += (list.empty() ? "" : ", ") + k;
      r.fail(f + ".class", fmt::format("unknown class \"{}\" (expected one of: {})", a.cls, list));
    }
    if (v.contains("category")) a.category = r.string(v["category"], f + ".category");
    if (v.contains("source")) a.source = r.string(v["source"], f + ".source");
    if (v.contains("cas_min_kt")) a.cas_min_kt = r.number(v["cas_min_kt"], f + ".cas_min_kt", 0, 1000, true);
    if (v.contains("cas_max_kt")) a.cas_max_kt = r.number(v["cas_max_kt"], f + ".cas_max_kt", 0, 1000, true);
    if (a.cas_min_kt >= a.cas_max_kt) {
      r.fail(f + ".cas_max_kt", fmt::format("expected more than cas_min_kt ({}), got {}", a.cas_min_kt, a.cas_max_kt));
    }
    if (v.contains("cruise_cas_kt"))
      a.cruise_cas_kt = r.number(v["cruise_cas_kt"], f + ".cruise_cas_kt", 0, 1000, true);
    if (a.cruise_cas_kt < a.cas_min_kt || a.cruise_cas_kt > a.cas_max_kt) {
      r.fail(f + ".cruise_cas_kt", fmt::format("expected a speed in the envelope [{}, {}] kt, got {}", a.cas_min_kt,
                                               a.cas_max_kt, a.cruise_cas_kt));
    }
    if (v.contains("accel_kt_s")) a.accel_kt_s = r.number(v["accel_kt_s"], f + ".accel_kt_s", 0, 100, true);
    if (v.contains("fuel")) read_fuel(r, v["fuel"], f + ".fuel", a.fuel);
    fleet.types[a.name] = a;
  }
}

json fleet_to_json(const Fleet& fleet, const std::vector<std::string>& names) {
  json types = json::object(), classes = json::object(), pairs = json::array();
  for (const std::string& n : names) {
    const AircraftType& a = fleet.types.at(n);
    json t = {{"class", a.cls},
              {"category", a.category},
              {"source", a.source},
              {"cas_min_kt", a.cas_min_kt},
              {"cas_max_kt", a.cas_max_kt},
              {"cruise_cas_kt", a.cruise_cas_kt},
              {"accel_kt_s", a.accel_kt_s}};
    if (a.fuel.known) {
      t["fuel"] = {
          {"source", a.fuel.source}, {"mass_kg", a.fuel.mass_kg}, {"tas_kt", a.fuel.tas_kt}, {"kg_s", a.fuel.kg_s}};
      if (a.fuel.substitute) t["fuel"]["substitute"] = true;
    } else {
      t["fuel"] = nullptr;
    }
    types[n] = t;
    classes[a.cls] = {{"separation_nm", fleet.class_nm.at(a.cls)}};
  }
  for (const auto& [k, nm] : fleet.pair_nm) {
    if (classes.contains(k.first) && classes.contains(k.second))
      pairs.push_back({{"classes", {k.first, k.second}}, {"separation_nm", nm}});
  }
  return {{"classes", classes}, {"class_pairs", pairs}, {"types", types}};
}

const Fleet& builtin_fleet() {
  static const Fleet kFleet = [] {
    const std::string source = "builtin:data/aircraft_types.json";
    json doc = parse_json(std::string(builtin_fleet_text()), source);
    Reader r(source);
    r.only_keys(doc, "", {"about", "classes", "class_pairs", "types"});
    Fleet f;
    read_fleet(r, doc, f);
    return f;
  }();
  return kFleet;
}

}  // namespace airlane::core
