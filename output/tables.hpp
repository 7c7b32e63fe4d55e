// Tables of episode metrics for one or more controllers (text and JSON)
#pragma once
#include <functional>
#include <optional>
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
// a controller's difference to the rule, episode by episode: both flew the same instances and
// episodes, and every draw (traffic, uncertainty) is keyed by them, so each pair of episodes saw
// the same sector. Mean of (controller - rule) over the n episodes and its normal-approximation
// 95 % interval (mean ± 1.96 sd / sqrt n): whether a lead over these episodes is more than their
// noise. Empty when the two did not fly the same (instance, episode) pairs or n < 2.
struct PairedDiff {
  int n = 0;
  double mean = 0, lo = 0, hi = 0;
};
std::optional<PairedDiff> paired_difference(const ControllerResult& c, const ControllerResult& rule,
                                            const std::function<double(const kernels::EpisodeRecord&)>& metric);
// "mean [lo, hi]" as the text table prints it, in at most 30 characters
std::string paired_cell(const PairedDiff& p);
// mean ± std, median of every metric (goals, conflicted, LOS pairs, spawned, resolution, delay, LOS
// pairs per conflict point) per controller, and where a "rule" result is among them every other
// controller's paired difference to it in resolution rate and LOS pairs
std::string episode_table(const core::Sector& sec, const std::vector<ControllerResult>& results);
// the same as JSON: {"scenario", "controllers": {name: {"metrics": {...}, "mean_goals", ..., "vs_rule":
// {"episodes", "resolution_rate": {"mean", "lo", "hi"}, "los_pairs": {...}}}}}
std::string episode_json(const core::Sector& sec, const std::vector<ControllerResult>& results);

}  // namespace airlane::output
