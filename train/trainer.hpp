// `airlane train`: rollouts, PPO updates, logging, evaluation, checkpoints, resume.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/sector.hpp"
#include "train/config.hpp"
#include "train/policy.hpp"
#include "train/sectors.hpp"
#include "train/selection.hpp"

namespace airlane::train {

// avg <- d avg + (1 - d) live, d = min(ema, (1 + it) / (10 + it)) after update number `it` (1, 2, ...),
// so early averages follow the fast-moving weights; ema = 0 copies them
void average_params(std::vector<float>& avg, const std::vector<float>& live, float ema, int64_t it);

struct TrainResult {
  int exit_code = 0;  // 0, 1 (non-finite values), 130 (SIGINT), 143 (SIGTERM)
  std::string best_checkpoint;
  double best_score = 0;
  double seconds_to_best = 0;
  double agent_steps = 0, elapsed_s = 0;  // over the whole run (a resumed run: since its start)
};

// runs a training into directory `out`; resume continues ckpt_last.bin there. SIGINT and SIGTERM
// save ckpt_last.bin and return 130 / 143.
TrainResult run_training(const TrainConfig& cfg, const std::string& out, bool resume, bool quiet = false);

}  // namespace airlane::train
