// The run directory's logs: metrics.csv (one row per iteration), episodes.csv (one row per
// training episode) and curve.svg. Columns are listed once (AIRLANE_METRICS_COLUMNS); resume
// reads the files back by column name.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace airlane::train {

// name, format; episode columns are the episodes that finished in that rollout (nan when none),
// eval_* the evaluations (nan between them), *_s phases the seconds each part of the iteration took,
// shield_rate the actions the training shield replaced per agent-step (0 without one); a column
// added later is appended, and reads nan in the rows of a run logged before it existed
// clang-format off
#define AIRLANE_METRICS_COLUMNS(X) \
  X(iteration, "{:.0f}")           \
  X(elapsed_s, "{:.2f}")           \
  X(agent_steps, "{:.0f}")         \
  X(agent_steps_per_s, "{:.0f}")   \
  X(episodes, "{:.0f}")            \
  X(mean_goals, "{:.4f}")          \
  X(mean_conflicted, "{:.4f}")     \
  X(mean_los_pairs, "{:.4f}")      \
  X(mean_delay_s, "{:.2f}")        \
  X(los_rate, "{:.5f}")            \
  X(policy_loss, "{:.6g}")         \
  X(value_loss, "{:.6g}")          \
  X(entropy, "{:.6g}")             \
  X(approx_kl, "{:.6g}")           \
  X(clip_frac, "{:.6g}")           \
  X(explained_var, "{:.4f}")       \
  X(grad_norm, "{:.4f}")           \
  X(lr, "{:.3g}")                  \
  X(ent_coef, "{:.3g}")            \
  X(eval_goals, "{:.4f}")          \
  X(eval_los_pairs, "{:.4f}")      \
  X(eval_delay_s, "{:.2f}")        \
  X(rollout_s, "{:.4f}")           \
  X(update_s, "{:.4f}")            \
  X(eval_s, "{:.4f}")              \
  X(save_s, "{:.4f}")              \
  X(shield_rate, "{:.5f}")         \
  X(eval_fuel_kg, "{:.2f}")
// clang-format on

struct MetricsRow {
#define AIRLANE_DECLARE(name, spec) double name = 0;
  AIRLANE_METRICS_COLUMNS(AIRLANE_DECLARE)
#undef AIRLANE_DECLARE
};

struct EpisodeRow {
  int64_t iteration = 0;
  int env = 0, episode = 0, goals = 0, conflicted = 0, los_pairs = 0, spawned = 0;
  double delay_s = 0;
};

class RunLog {
 public:
  std::vector<MetricsRow> metrics;
  std::vector<EpisodeRow> episodes;

  // the rows of `dir`'s logs up to iteration `upto` (resume); throws core::InputError naming the
  // file and line of a row it cannot read
  void load(const std::string& dir, int64_t upto);
  // metrics.csv, episodes.csv and curve.svg into `dir`, each written atomically
  void write(const std::string& dir, const std::string& scenario, int aircraft_per_episode) const;

  static std::string metrics_header();
  static std::string metrics_line(const MetricsRow& r);
};

// the console line of one iteration: rate, the rollout's episodes, the last evaluation, the time
// left (`remaining_s`, infinite: no limit); `episodes` is the run's total so far
std::string progress_line(const MetricsRow& r, std::size_t episodes, double remaining_s);

}  // namespace airlane::train
