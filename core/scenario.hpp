// A scenario: what a user writes in a file (routes, arrivals, envelope, rules). Validated once at
// the edge; everything derived from it lives in Sector (core/sector.hpp).
#pragma once
#include <stdexcept>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace airlane::core {

struct Point {
  double x_nm = 0, y_nm = 0;
};

enum class ArrivalKind { kChoice, kExponential };

struct Arrival {
  ArrivalKind kind = ArrivalKind::kChoice;
  std::vector<double> choices_s = {240, 300, 360};  // kChoice: uniform over these gaps [s]
  double mean_s = 300;                              // kExponential: mean gap [s]
};

struct Route {
  std::string name;
  std::vector<Point> waypoints;  // entry first, exit last
  Arrival arrival;
};

enum class OnConflict { kContinue, kRemove };
enum class ClosestOver { kAll, kNeighbours };
// the observation (README, "Observation"): the paper's, or "timing", where two slots of every
// neighbour block carry when the pair reaches the point they share (crossing, merge, or the
// trailing aircraft's place on a common path) instead of a constant and the neighbour's own
// distance to its next conflict point
enum class Observation { kPaper, kTiming };
// "paper" | "timing"; throws InputError naming `field`
Observation parse_observation(const std::string& name, const std::string& field);
const char* observation_name(Observation o);

struct Scenario {
  std::string name = "unnamed";
  std::string source;  // the file it came from (for error messages)
  double flight_level = 250;
  std::string aircraft_type = "B744";
  double cas_min_kt = 140;      // OpenAP B744 at FL250 (REFERENCE.md 4)
  double cas_max_kt = 349;
  double accel_kt_s = 0.9719;   // longitudinal limit on TAS, both ways
  double initial_cas_kt = 280;  // fixed initial CAS unless initial_cas_range_kt is set
  bool initial_cas_uniform = false;
  double initial_cas_lo_kt = 280, initial_cas_hi_kt = 280;
  int aircraft_per_episode = 30;
  double separation_nm = 3;
  double decision_interval_s = 12;
  double substep_s = 1;
  OnConflict on_conflict = OnConflict::kContinue;
  int neighbours = 3;
  Observation observation = Observation::kPaper;
  double reward_alpha = 0.1, reward_beta = 0.005;
  double reward_los_nm = 3, reward_outer_nm = 10;
  // the delay term (off in the paper): each physics sub-step adds -w (dt - progress / initial speed),
  // so an aircraft's rewards sum to -w x its delay [s]
  double reward_delay_per_s = 0;
  ClosestOver closest_over = ClosestOver::kAll;
  std::vector<Route> routes;
};

// parse + validate; `source` names the file in error messages
Scenario parse_scenario(const std::string& json_text, const std::string& source);
Scenario load_scenario_file(const std::string& path);
// "case1", "case2", ... or a path to a JSON file
Scenario load_scenario(const std::string& name_or_path);
std::vector<std::string> builtin_scenario_names();
std::string scenario_to_json(const Scenario& s);
// every route's inter-arrival gaps multiplied by `scale` (> 0): scale < 1 is denser traffic
Scenario scale_arrivals(Scenario s, double scale);
// "1,0.8,0.6": inter-arrival multipliers in (0, 100], distinct, lightest traffic first; a bad
// cell throws InputError naming `what` (the option or field) and the cell
std::vector<double> parse_arrival_scales(const std::string& text, const std::string& what);
// the nominal arrival rate: sum over routes of 3600 / mean gap [aircraft per hour]
double arrivals_per_hour(const Scenario& s);

}  // namespace airlane::core
