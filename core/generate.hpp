// A family of sectors to draw from (`airlane scenario generate`, training across sectors). The family
// is documented in the README ("Generated sectors"); every drawn sector passes the scenario validator.
#pragma once
#include <cstdint>
#include <string>

#include "core/scenario.hpp"

namespace airlane::core {

struct Range {
  double lo, hi;
};

struct Family {
  Range routes{2, 5};                 // number of routes (integers)
  double box_nm = 150;                // every waypoint inside [-box/2, box/2]^2
  Range length_nm{80, 160};           // route length
  Range crossing_angle_deg{30, 150};  // between the two routes' directions at a crossing
  Range merge_angle_deg{20, 70};      // between the two incoming legs at a merge
  double merge_probability = 0.35;    // a route after the first merges into an earlier one
  double min_cp_spacing_nm = 15;      // between distinct conflict points
  double min_cp_from_start_nm = 30;   // from every conflict point to every route's start
  double min_start_spacing_nm = 13;   // between route starts (all routes spawn at t = 0)
  double choice_probability = 0.5;    // arrivals {g, g+60, g+120} s, else exponential
  Range choice_base_gap_s{120, 300};  // g
  Range exponential_mean_s{150, 400};
  Range aircraft_per_episode{20, 50};  // integers
  int max_attempts = 20000;            // rejection sampling gives up after this many draws
};

// which generated sectors are for what, so none is both trained on and scored: training draw d,
// sector j (j < 256) has the run's seed in the high word; held-out selection sectors are
// kFamilySelectSeed + k, the reporting set (`eval --generated`) kFamilyReportSeed + k
inline uint64_t family_train_seed(uint64_t run_seed, int64_t draw, int j) {
  return (run_seed << 32) | (uint64_t(draw) << 8) | uint64_t(j);
}
inline constexpr uint64_t kFamilySelectSeed = 1000000000, kFamilyReportSeed = 2000000000;

// parses and checks a family file; errors name the field
Family parse_family(const std::string& json_text, const std::string& source);
Family load_family(const std::string& path);
std::string family_to_json(const Family& f);

// sector `seed` of the family (deterministic); throws InputError if no draw satisfies the family
Scenario generate_scenario(const Family& f, uint64_t seed);

// why a scenario is outside the family ("" when inside): the checks generate_scenario applies
std::string family_violation(const Family& f, const Scenario& s);

}  // namespace airlane::core
