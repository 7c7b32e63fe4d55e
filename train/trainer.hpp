// `airlane train`: rollouts, PPO updates, logging, evaluation, checkpoints, resume.
#pragma once
#include <cstdint>
#include <string>

#include "train/learner.hpp"

namespace airlane::train {

struct TrainConfig {
  std::string scenario = "case1";
  std::string preset = "default";
  int envs = 128;
  int horizon = 64;              // decision steps per rollout
  int64_t iterations = 0;        // 0: until max_minutes
  double max_minutes = 15;
  uint64_t seed = 1;
  int threads = 0;
  UpdateConfig update;
  float lr = 1e-3f, lr_final = 3e-4f;         // linear over anneal_iterations
  float ent_coef = 0.01f, ent_final = 0.0f;
  // the evaluated, kept and exported policy is an exponential moving average of the weights the
  // optimiser produces (decay per iteration, warmed up by average_params); 0 = the weights as is
  float param_ema = 0.99f;
  int64_t anneal_iterations = 400;
  int eval_every = 20;           // iterations
  int eval_episodes = 256;       // greedy, held-out seeds, for the best checkpoint
  int confirm_episodes = 1024;   // a candidate for best is scored again with these many more (0: off)
  int save_every = 10;
  double stop_goals = 0;         // stop once an evaluation reaches this mean (0: never)
};

// "default" (tuned for wall clock) or "paper" (the paper's hyperparameters)
TrainConfig preset_config(const std::string& name);
// applies the keys of a JSON object onto cfg; throws core::ScenarioError naming file and field
void apply_config_json(TrainConfig& cfg, const std::string& json_text, const std::string& source);
std::string config_to_json(const TrainConfig& cfg);

// avg <- d avg + (1 - d) live, d = min(ema, (1 + it) / (10 + it)) after update number `it` (1, 2, ...),
// so early averages follow the fast-moving weights; ema = 0 copies them
void average_params(std::vector<float>& avg, const std::vector<float>& live, float ema, int64_t it);

struct TrainResult {
  int exit_code = 0;
  std::string best_checkpoint;
  double best_score = 0;
  double seconds_to_best = 0;
};

// runs a training into directory `out`; resume continues ckpt_last.bin there
TrainResult run_training(const TrainConfig& cfg, const std::string& out, bool resume, bool quiet = false);

}  // namespace airlane::train
