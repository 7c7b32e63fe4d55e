// A scenario: what a user writes in a file (routes, arrivals, envelope, rules). Validated once at
// the edge; everything derived from it lives in Sector (core/sector.hpp).
#pragma once
#include <stdexcept>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/fleet.hpp"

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
  // the types flown on this route with their probabilities (summing to 1), drawn per aircraft;
  // empty: every aircraft is the scenario's own `aircraft`
  std::vector<std::pair<std::string, double>> mix;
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

// a level of the uncertain world: fixed (lo == hi) or, for training, drawn per episode uniformly
// from [lo, hi]
struct Level {
  double lo = 0, hi = 0;
  bool on() const { return hi > 0; }
};

// the uncertain world (docs/model.md, "Uncertainty"). Observations, pilots and wind only: LOS,
// goals and the reward are measured on the true state.
struct Uncertainty {
  // surveillance: every other aircraft is reported with Gaussian along-track and cross-track
  // position error and speed error (sigma per axis), fresh every observation, or with `bias` one
  // error drawn at spawn and held for the flight; `own`: the ownship's state is reported too
  Level position_sigma_nm, speed_sigma_kt;
  bool bias = false, own = false;
  Level dropout;  // P(an aircraft's report is missing from an observation, for every observer)
  // pilots: an advisory (a change of the commanded speed) takes effect after a delay uniform in
  // [response_lo_s, response_hi_s]; a newer advisory replaces one not yet applied
  double response_lo_s = 0, response_hi_s = 0;
  Level ignore;         // P(an advisory is not followed)
  Level uncooperative;  // P(an aircraft follows no advisory of its flight: it keeps its initial speed)
  // wind: per episode uniform in speed [0, wind_max_kt], direction uniform; optionally one new
  // draw at a time uniform in [wind_change_lo_s, wind_change_hi_s] (off: hi < 0)
  Level wind_max_kt;
  double wind_change_lo_s = -1, wind_change_hi_s = -1;

  bool surveillance() const { return position_sigma_nm.on() || speed_sigma_kt.on() || dropout.on(); }
  bool pilots() const { return response_hi_s > 0 || ignore.on() || uncooperative.on(); }
  bool wind() const { return wind_max_kt.on(); }
  bool any() const { return surveillance() || pilots() || wind(); }
};
// the upper bound of response_s [s]
inline constexpr double kMaxResponseS = 600;

struct Scenario {
  std::string name = "unnamed";
  std::string source;  // the file it came from (for error messages)
  double flight_level = 250;
  std::string aircraft_type = "B744";
  double cas_min_kt = 140;  // OpenAP B744 at FL250 (REFERENCE.md 4)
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
  // two more own features: the ownship type's minimum and maximum cruise TAS on the speed feature's
  // scale (a mixed fleet's policy learns where its own envelope ends; docs/model.md, "Fleets")
  bool observe_envelope = false;
  double reward_alpha = 0.1, reward_beta = 0.005;
  double reward_los_nm = 3, reward_outer_nm = 10;
  // the delay term (off in the paper): each physics sub-step adds -w (dt - progress / initial speed),
  // so an aircraft's rewards sum to -w x its delay [s]
  double reward_delay_per_s = 0;
  // the cost terms (off in the paper): -w per kg of fuel burnt, -w per advisory (a change of the
  // commanded speed), charged in the step they happen
  double reward_fuel_per_kg = 0, reward_per_advisory = 0;
  // -w per kg burnt beyond what the aircraft's nominal cruise burns over the same distance flown:
  // like the delay term, it sums to -w (fuel - the nominal flight's fuel) over a flight, but each
  // step's charge is >= 0 near the nominal cruise (the least fuel per nmi), so flying slow, which
  // burns less per second and more per nmi, is never paid as a saving step by step
  double reward_fuel_excess_per_kg = 0;
  bool reward_accumulates() const {
    return reward_delay_per_s != 0 || reward_fuel_per_kg != 0 || reward_per_advisory != 0 ||
           reward_fuel_excess_per_kg != 0;
  }
  ClosestOver closest_over = ClosestOver::kAll;
  Uncertainty uncertainty;
  Fleet fleet = builtin_fleet();  // the types a route's mix may name (data/aircraft_types.json + the scenario's own)
  std::vector<Route> routes;
  bool mixed() const;  // some route has a mix
};

// parse + validate; `source` names the file in error messages
Scenario parse_scenario(const std::string& json_text, const std::string& source);
Scenario load_scenario_file(const std::string& path);
// "case1", "case2", ... or a path to a JSON file
Scenario load_scenario(const std::string& name_or_path);
std::vector<std::string> builtin_scenario_names();
std::string scenario_to_json(const Scenario& s);
// the scenario with a JSON merge patch (RFC 7386) over its file form: {"reward": {"los_nm": 4}};
// the result is validated as a scenario file is, errors naming `source`
Scenario patch_scenario(const Scenario& s, const nlohmann::json& patch, const std::string& source);
// the scenario with an `uncertainty` block (JSON text, or a named level: "exact", "realistic")
// patched over its own: keys given replace the scenario's, the others stay; `source` names it in errors
Scenario patch_uncertainty(Scenario s, const std::string& json_or_name, const std::string& source);
// one key of the block set from text ("position_sigma_nm=0.25", "response_s=6:18", "bias=true"),
// as the sweeps and `--set` write it
Scenario set_uncertainty(Scenario s, const std::string& key, const std::string& value, const std::string& source);
std::string uncertainty_to_json(const Uncertainty& u);
// every route's inter-arrival gaps multiplied by `scale` (> 0): scale < 1 is denser traffic
Scenario scale_arrivals(Scenario s, double scale);
// "1,0.8,0.6": inter-arrival multipliers in (0, 100], distinct, lightest traffic first; a bad
// cell throws InputError naming `what` (the option or field) and the cell
std::vector<double> parse_arrival_scales(const std::string& text, const std::string& what);
// the nominal arrival rate: sum over routes of 3600 / mean gap [aircraft per hour]
double arrivals_per_hour(const Scenario& s);

}  // namespace airlane::core
