// Aircraft types and separation classes (docs/model.md, "Fleets"): the table shipped as
// data/aircraft_types.json, which a scenario may extend (its own "types", "classes",
// "class_pairs"). A type gives the CAS envelope at the level, the acceleration, the nominal cruise
// speed, a fuel-flow table and a separation class; a pair of classes is separated by its entry in
// the class-pair table, else by the larger of the two classes' minima.
#pragma once
#include <array>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/json_reader.hpp"

namespace airlane::core {

// fuel flow [kg/s] of level unaccelerated flight as a function of TAS: the table, and the
// polynomial of degree <= 4 in x = (clamp(tas, lo, hi) - center) / scale fitted to it by least
// squares, which the kernels evaluate every sub-step (one expression, no table lookups). Outside
// the table's speeds the flow follows the drag law of that side: x (tas / hi)^2 above it
// (parasitic drag), x (lo / tas)^2 below it (induced drag)
struct FuelModel {
  bool known = false;       // false: the type has no model (its fuel is not reported)
  bool substitute = false;  // the table is derived from another type's (documented in source)
  std::string source;
  double mass_kg = 0;
  std::vector<double> tas_kt, kg_s;
  double lo = 0, hi = 0, center = 0, scale = 1;
  std::array<double, 5> c{};      // c[0] + c[1] x + ... + c[4] x^4
  double max_rel_error = 0;       // of the fit at the table's points
  double flow(double tas) const;  // the fit at TAS [kt], in double
};

struct AircraftType {
  std::string name, cls, category, source;
  double cas_min_kt = 0, cas_max_kt = 0, cruise_cas_kt = 0, accel_kt_s = 0;
  FuelModel fuel;
};

struct Fleet {
  std::map<std::string, double> class_nm;                         // separation minimum per class [nm]
  std::map<std::pair<std::string, std::string>, double> pair_nm;  // overrides, key (a, b) with a <= b
  std::map<std::string, AircraftType> types;
  // the minimum between two classes: the table's entry, else the larger of the two
  double pair_minimum(const std::string& a, const std::string& b) const;
};

// the shipped table (data/aircraft_types.json, embedded at build time)
const Fleet& builtin_fleet();
// reads "classes", "class_pairs" and "types" of `doc` (the table file, or a scenario) over `fleet`:
// a class or type named again replaces the fields it gives (a new type must give them all);
// every error names the source and field
void read_fleet(const Reader& r, const nlohmann::json& doc, Fleet& fleet);
// the types named in `names` with their classes and class pairs, as the blocks read_fleet reads
nlohmann::json fleet_to_json(const Fleet& fleet, const std::vector<std::string>& names);

}  // namespace airlane::core
