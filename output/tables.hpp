// Tables of episode metrics for one or more controllers (text and JSON)
#pragma once
#include <string>
#include <vector>

#include "core/sector.hpp"
#include "kernels/runner.hpp"

namespace airlane::output {

struct ControllerResult {
  std::string name;
  std::vector<kernels::EpisodeRecord> episodes;
  double shield_rate = -1;  // behind a shield: actions it replaced per aircraft-decision (-1: no shield)
};
// mean ± std, median of every metric (goals, conflicted, LOS pairs, spawned, resolution, delay, LOS
// pairs per conflict point) per controller
std::string episode_table(const core::Sector& sec, const std::vector<ControllerResult>& results);
// the same as JSON: {"scenario", "controllers": {name: {"metrics": {...}, "mean_goals", ...}}}
std::string episode_json(const core::Sector& sec, const std::vector<ControllerResult>& results);

}  // namespace airlane::output
