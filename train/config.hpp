// Training settings: one struct, its presets, and its JSON form (RUN/config.json, --config, the
// checkpoint's metadata). The JSON keys are listed once, in AIRLANE_TRAIN_CONFIG_FIELDS.
#pragma once
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "train/learner.hpp"

namespace airlane::train {

struct TrainConfig {
  std::string scenario = "case1";  // one sector, or several separated by commas (trained on together)
  // "generated": train across sectors drawn from the family (core/generate.hpp) instead of `scenario`;
  // family_sectors at a time, redrawn every family_redraw iterations, the best checkpoint selected
  // on family_eval_sectors held-out generated sectors
  std::string family;
  std::string family_file;  // "" = the documented default family
  int family_sectors = 8, family_redraw = 50, family_eval_sectors = 8;
  std::string preset = "default";
  int envs = 128;
  int horizon = 64;              // decision steps per rollout
  int64_t iterations = 0;        // 0: until max_minutes
  double max_minutes = 15;
  uint64_t seed = 1;
  int threads = 0;
  // the update's reduction units (learner.hpp): contiguous blocks of each sector's instances, at
  // most envs per sector; a seed and shard count give one result on any ranks x threads
  int shards = kDefaultShards;
  std::string precision = "fp32";  // the network's products: fp32 | bf16 (oneDNN) | eigen (the reference)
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
  std::string init;              // warm start: a checkpoint whose policy weights start this run
  double reward_delay_per_s = 0;  // > 0: replaces the scenario's reward.delay_per_s (0: keep it)
  // > 0: replace the scenario's reward.fuel_per_kg and reward.per_advisory (0: keep them)
  double reward_fuel_per_kg = 0, reward_per_advisory = 0;
  // > 0: replaces the scenario's reward.los_nm (0: keep it); above the separation it trains a safety
  // buffer: closer than this costs what a loss of separation costs, goals and LOS still count at separation_nm
  double reward_los_nm = 0;
  // the network's encoder (train/mlp.hpp): "paper" (N closest -> FC 32) or "attention"; for
  // attention, enc_dim is the neighbour embedding's width and heads x head_dim the attended width
  std::string encoder = "paper";
  int enc_dim = 32, heads = 2, head_dim = 16;
  int neighbours = 0;  // > 0: the neighbours observed (replaces the scenario's "neighbours")
  std::string observation;  // "paper" | "timing" replaces the scenario's "observation" ("": keep it)
  // "1,0.8,0.6": every sector is trained on at each of these inter-arrival multipliers (one
  // sector each, core::scale_arrivals; < 1 is denser traffic); "" = at its own rate only
  std::string arrival_scales;
  // how a policy's scores on several sectors (arrival scales, sectors, held-out generated ones) make
  // its selection score: "mean" over them, or the "worst" one (what a capacity figure depends on)
  std::string select = "mean";
  // the world trained in: a named level (exact, realistic) or a JSON object of the scenario's
  // uncertainty block patched over each sector's own; a level given as [lo, hi] is drawn per
  // episode, so every instance meets a range of worlds ("" = the scenario's)
  std::string uncertainty;
};

// every setting: its JSON key and the member it maps to (to_json, from_json and validation use this)
#define AIRLANE_TRAIN_CONFIG_FIELDS(X)                                                              \
  X(scenario, scenario) X(preset, preset) X(envs, envs) X(horizon, horizon) X(iterations, iterations) \
  X(max_minutes, max_minutes) X(seed, seed) X(threads, threads) X(shards, shards) X(precision, precision) X(epochs, update.epochs)              \
  X(minibatch, update.minibatch) X(gamma, update.gamma) X(lambda, update.lambda)                     \
  X(normalize_adv, update.normalize_adv) X(max_grad_norm, update.max_grad_norm)                      \
  X(clip, update.ppo.clip) X(vf_coef, update.ppo.vf_coef) X(adam_beta1, update.adam.beta1)            \
  X(adam_beta2, update.adam.beta2) X(adam_eps, update.adam.eps) X(lr, lr) X(lr_final, lr_final)       \
  X(ent_coef, ent_coef) X(ent_final, ent_final) X(anneal_iterations, anneal_iterations)               \
  X(param_ema, param_ema) X(eval_every, eval_every) X(eval_episodes, eval_episodes)                   \
  X(confirm_episodes, confirm_episodes) X(save_every, save_every) X(stop_goals, stop_goals) \
  X(reward_delay_per_s, reward_delay_per_s) X(reward_los_nm, reward_los_nm) \
  X(reward_fuel_per_kg, reward_fuel_per_kg) X(reward_per_advisory, reward_per_advisory) X(init, init) \
  X(family, family) X(family_file, family_file) X(family_sectors, family_sectors) X(family_redraw, family_redraw) \
  X(family_eval_sectors, family_eval_sectors) X(encoder, encoder) X(enc_dim, enc_dim) X(heads, heads) \
  X(head_dim, head_dim) X(neighbours, neighbours) X(observation, observation) X(arrival_scales, arrival_scales) \
  X(select, select) X(uncertainty, uncertainty)

// "default" (tuned for wall clock) or "paper" (the paper's hyperparameters); throws core::InputError
TrainConfig preset_config(const std::string& name);
nlohmann::json config_to_json(const TrainConfig& cfg);
// applies the keys of a JSON object onto cfg (unknown keys, wrong types and out-of-range values
// throw core::InputError naming `source` and the field)
void apply_config(TrainConfig& cfg, const nlohmann::json& j, const std::string& source);
// the same from a file's text (parse errors name the file, line and column)
void apply_config_json(TrainConfig& cfg, const std::string& json_text, const std::string& source);

}  // namespace airlane::train
