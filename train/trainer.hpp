// `airlane train`: rollouts, PPO updates, logging, evaluation, checkpoints, resume.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/sector.hpp"
#include "train/config.hpp"
#include "train/policy.hpp"

namespace airlane::train {

// avg <- d avg + (1 - d) live, d = min(ema, (1 + it) / (10 + it)) after update number `it` (1, 2, ...),
// so early averages follow the fast-moving weights; ema = 0 copies them
void average_params(std::vector<float>& avg, const std::vector<float>& live, float ema, int64_t it);

// a policy's greedy score for best-checkpoint selection: goals first; among equals, less delay
struct SelectionScore {
  double goals = 0, los_pairs = 0, delay_s = 0, score = 0;
  int episodes = 0;
  bool confirmed = false;  // the confirmation episodes are included
};
// screening over cfg.select_episodes held-out episodes (seed cfg.seed + kScreenSeed); when that is a
// candidate (score >= best_so_far) and cfg.confirm_episodes > 0, scored again over all of those plus
// cfg.confirm_episodes more (seed cfg.seed + kConfirmSeed): one lucky screening cannot win
inline constexpr uint64_t kScreenSeed = 1000003, kConfirmSeed = 2000003;
SelectionScore selection_score(const core::Sector& sec, Policy& pol, const TrainConfig& cfg, double best_so_far);
// the same over several sectors: each gets select_episodes / n (confirm_episodes / n) episodes, at least
// 16; the scores are the means over sectors, or (cfg.select "worst") the lowest-scoring sector's
SelectionScore selection_score(const std::vector<const core::Sector*>& sectors, Policy& pol, const TrainConfig& cfg,
                               double best_so_far);

struct TrainResult {
  int exit_code = 0;  // 0, 1 (non-finite values), 130 (SIGINT), 143 (SIGTERM)
  std::string best_checkpoint;
  double best_score = 0;
  double seconds_to_best = 0;
  double agent_steps = 0, elapsed_s = 0;  // over the whole run (a resumed run: since its start)
};

// a sector as the config trains (and evaluates) it: the scenario patch, then the uncertainty
core::Scenario as_trained(core::Scenario s, const TrainConfig& cfg);

// the sectors trained on during family draw `draw` (0 when not a family run): the listed or drawn
// ones, with the config's reward and observation, each at every arrival scale when there are any
std::vector<core::Scenario> training_scenarios(const TrainConfig& cfg, int64_t draw);

// runs a training into directory `out`; resume continues ckpt_last.bin there. SIGINT and SIGTERM
// save ckpt_last.bin and return 130 / 143.
TrainResult run_training(const TrainConfig& cfg, const std::string& out, bool resume, bool quiet = false);

}  // namespace airlane::train
