// per-episode metrics, accumulated by the event handlers of one sector instance
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace airlane::core {

struct EpisodeMetrics {
  int32_t spawned = 0;
  int32_t goals = 0;          // exited without ever being in LOS
  int32_t conflicted = 0;     // aircraft ever in LOS
  int32_t exited = 0;
  int32_t removed = 0;        // on_conflict = remove
  int32_t los_pairs = 0;      // unordered pairs, each counted once per episode
  int32_t spawn_delayed = 0;  // spawns postponed for want of a free slot (should stay 0)
  double delay_sum_s = 0;     // sum over exited aircraft of (flight time - time at initial speed)
  int32_t delay_n = 0;
  double mean_delay_s() const { return delay_n ? delay_sum_s / delay_n : 0.0; }
};

// summary of many episodes: mean, std, median of each column
struct MetricSummary {
  std::string name;
  double mean = 0, std = 0, median = 0, min = 0, max = 0;
};
MetricSummary summarize(const std::string& name, std::vector<double> values);

}  // namespace airlane::core
