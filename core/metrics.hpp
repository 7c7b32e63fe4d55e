// per-episode metrics, accumulated by the event handlers of one sector instance
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace airlane::core {

// every field of the metrics, one list: declaration, checkpoint I/O, hashing and comparison
#define AIRLANE_METRIC_FIELDS(X)                                                                    \
  X(int32_t, spawned)                                                                               \
  X(int32_t, goals)      /* exited without ever being in LOS */                                     \
  X(int32_t, conflicted) /* aircraft ever in LOS */                                                 \
  X(int32_t, exited)                                                                                \
  X(int32_t, removed)       /* on_conflict = remove */                                              \
  X(int32_t, los_pairs)     /* unordered pairs, each counted once per episode */                    \
  X(int32_t, spawn_delayed) /* spawns postponed for want of a free slot (should stay 0) */          \
  X(double, delay_sum_s)    /* sum over exited aircraft of (flight time - time at initial speed) */ \
  X(int32_t, delay_n)                                                                               \
  X(double, early_sum_s) /* sum over exited aircraft of max(0, nominal - flight time) */            \
  X(double, late_sum_s)  /* ... of max(0, flight time - nominal) */                                 \
  X(double, fuel_kg_sum) /* fuel of the aircraft that left, over those whose type has a model */    \
  X(int32_t, fuel_n)                                                                                \
  X(int32_t, advisories) /* changes of the commanded speed, aircraft that left */                   \
  X(int32_t, left)       /* aircraft that left (exited + removed) */

struct EpisodeMetrics {
#define AIRLANE_DECLARE(type, name) type name = 0;
  AIRLANE_METRIC_FIELDS(AIRLANE_DECLARE)
#undef AIRLANE_DECLARE
  double mean_delay_s() const { return delay_n ? delay_sum_s / delay_n : 0.0; }
  double mean_early_s() const { return delay_n ? early_sum_s / delay_n : 0.0; }
  double mean_late_s() const { return delay_n ? late_sum_s / delay_n : 0.0; }
  double mean_fuel_kg() const { return fuel_n ? fuel_kg_sum / fuel_n : 0.0; }
  double mean_advisories() const { return left ? double(advisories) / left : 0.0; }
};

// summary of many episodes: mean, std, median of each column
struct MetricSummary {
  std::string name;
  double mean = 0, std = 0, median = 0, min = 0, max = 0;
};
MetricSummary summarize(const std::string& name, std::vector<double> values);

}  // namespace airlane::core
