// Training settings: one struct, its presets, and its JSON form (RUN/config.json, --config, the
// checkpoint's metadata). The JSON keys are listed once, in AIRLANE_TRAIN_CONFIG_FIELDS.
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "kernels/control.hpp"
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
  std::string preset = "mlp";  // the struct's defaults are the mlp preset (experiments/mlp.json)
  int envs = 128;
  int horizon = 64;         // decision steps per rollout
  int64_t iterations = 0;   // 0: until max_minutes
  double max_minutes = 15;  // 0: until iterations
  uint64_t seed = 1;
  int threads = 0;
  // the update's reduction units (learner.hpp): contiguous blocks of each sector's instances, at
  // most envs per sector; a seed and shard count give one result on any ranks x threads
  int shards = kDefaultShards;
  std::string precision = "fp32";  // the network's products: fp32 | bf16 (oneDNN) | eigen (the reference)
  UpdateConfig update;
  float lr = 1e-3f, lr_final = 3e-4f;  // linear over anneal_iterations
  float ent_coef = 0.01f, ent_final = 0.0f;
  // the evaluated, kept and exported policy is an exponential moving average of the weights the
  // optimiser produces (decay per iteration, warmed up by average_params); 0 = the weights as is
  float param_ema = 0.99f;
  int64_t anneal_iterations = 400;
  int select_every = 20;        // iterations between evaluations for the best checkpoint
  int select_episodes = 256;    // greedy, held-out seeds, for the best checkpoint
  int confirm_episodes = 1024;  // a candidate for best is scored again with these many more (0: off)
  int save_every = 10;
  double stop_goals = 0;  // stop once an evaluation reaches this mean (0: never)
  std::string init;       // warm start: a checkpoint whose policy weights start this run
  // the network's encoder (train/mlp.hpp): "paper" (N closest -> FC 32) or "attention"; for
  // attention, enc_dim is the neighbour embedding's width and heads x head_dim the attended width
  std::string encoder = "paper";
  int enc_dim = 32, heads = 2, head_dim = 16;
  // "1,0.8,0.6": every sector is trained on at each of these inter-arrival multipliers (one
  // sector each, core::scale_arrivals; < 1 is denser traffic); "" = at its own rate only
  std::string arrival_scales;
  // how a policy's scores on several sectors (arrival scales, sectors, held-out generated ones) make
  // its selection score: "mean" over them, or the "worst" one (what a capacity figure depends on)
  std::string select = "mean";
  // among checkpoints of equal goals, the better one: "delay" (less late) or "fuel" (less fuel per
  // aircraft, for a reward with a fuel term: there being late can be the cheaper flight)
  std::string select_tiebreak = "delay";
  // goals the selection score gives up per unit of the tiebreak's quantity (s late or kg of fuel, per
  // aircraft): a trade-off rather than a tiebreak; 0: a tiebreak only (1e-4 per s, 1e-5 per kg)
  double select_weight = 0;
  // every this many iterations the averaged policy is kept as ckpt_<iteration>.bin too (0: none), so
  // that a selection rule can be studied after the run on the policies it chose among
  int keep_every = 0;
  // the world trained in: a named level (exact, realistic) or a JSON object of the scenario's
  // uncertainty block patched over each sector's own; a level given as [lo, hi] is drawn per
  // episode, so every instance meets a range of worlds ("" = the scenario's)
  std::string uncertainty;
  // a JSON merge patch (RFC 7386) over every sector trained on, in the scenario file's keys:
  // {"neighbours": 8, "observation": "timing", "reward": {"delay_per_s": 0.001, "los_nm": 4}}; layered
  // settings merge into it (null removes a key)
  nlohmann::json scenario_patch = nlohmann::json::object();
  // after training: the best checkpoint flown for this many episodes from eval_seed on each sector
  // trained on (a family run: on the built-in sectors), beside rule and hold (0: none)
  int eval_episodes = 0;
  uint64_t eval_seed = 2024;
  // trained behind a shield (kernels::shield_actions, "" | rule | cpa): the policy's action is
  // stored, the shield's flown (the shield is part of the world it learns in), and every action
  // it replaces costs shield_penalty in that aircraft's reward, so the policy learns to propose
  // what the shield accepts; selection and the evaluation after training fly behind it too
  std::string shield;
  float shield_penalty = 0.1f;
};

// every setting once: its JSON key, the member it maps to and its help text. The JSON form, the
// `airlane train` flags (--KEY-WITH-DASHES), --set KEY=VALUE, validation and the checkpoint's
// metadata all come from this list.
#define AIRLANE_TRAIN_CONFIG_FIELDS(X)                                                                          \
  X(scenario, scenario,                                                                                         \
    "the sector(s): a built-in name or FILE.json; several, separated by commas (or the flag "                   \
    "repeated), train one policy")                                                                              \
  X(preset, preset,                                                                                             \
    "the preset the settings start from: default | timing (= default) | mlp | paper "                           \
    "(experiments/NAME.json)")                                                                                  \
  X(envs, envs, "sector instances stepped together")                                                            \
  X(horizon, horizon, "decision steps per rollout")                                                             \
  X(iterations, iterations, "iterations in total (0: no limit); with max_minutes, whichever comes first")       \
  X(max_minutes, max_minutes,                                                                                   \
    "wall-clock budget in minutes (0: no limit; a preset's is lifted when only iterations "                     \
    "is given)")                                                                                                \
  X(seed, seed, "random seed")                                                                                  \
  X(threads, threads, "threads (0: all cores; under mpirun: per rank)")                                         \
  X(shards, shards,                                                                                             \
    "the update's reduction units (at most envs): one seed and shard count give the same weights "              \
    "on any ranks x threads")                                                                                   \
  X(precision, precision,                                                                                       \
    "the network's products: fp32 (oneDNN) | bf16 (fp32 where the CPU lacks it) | eigen "                       \
    "(the reference)")                                                                                          \
  X(epochs, update.epochs, "PPO epochs per iteration")                                                          \
  X(minibatch, update.minibatch, "transitions per minibatch")                                                   \
  X(gamma, update.gamma, "discount per decision")                                                               \
  X(lambda, update.lambda, "GAE lambda (1: Monte-Carlo returns)")                                               \
  X(normalize_adv, update.normalize_adv, "normalise advantages per minibatch (true/false)")                     \
  X(max_grad_norm, update.max_grad_norm, "gradient norm clip")                                                  \
  X(clip, update.ppo.clip, "PPO ratio clip")                                                                    \
  X(vf_coef, update.ppo.vf_coef, "value loss weight")                                                           \
  X(adam_beta1, update.adam.beta1, "Adam beta1")                                                                \
  X(adam_beta2, update.adam.beta2, "Adam beta2")                                                                \
  X(adam_eps, update.adam.eps, "Adam epsilon")                                                                  \
  X(lr, lr, "learning rate at the start")                                                                       \
  X(lr_final, lr_final, "learning rate after anneal_iterations (linear)")                                       \
  X(ent_coef, ent_coef, "entropy bonus at the start")                                                           \
  X(ent_final, ent_final, "entropy bonus after anneal_iterations")                                              \
  X(anneal_iterations, anneal_iterations, "iterations over which lr and ent_coef anneal")                       \
  X(param_ema, param_ema, "decay of the weight average that is evaluated and kept (0: the weights as trained)") \
  X(select_every, select_every, "iterations between evaluations for the best checkpoint")                       \
  X(select_episodes, select_episodes, "greedy episodes (held-out seeds) of each such evaluation")               \
  X(confirm_episodes, confirm_episodes, "further episodes that confirm a candidate for best (0: none)")         \
  X(save_every, save_every, "iterations between checkpoints")                                                   \
  X(stop_goals, stop_goals, "stop once an evaluation reaches this mean goals (0: never)")                       \
  X(init, init, "warm start from this checkpoint's policy (e.g. fine-tune a generalist)")                       \
  X(family, family, "generated: train across sectors drawn from the family (\"\": the scenario(s))")            \
  X(family_file, family_file, "the family file for family=generated (\"\": the documented family)")             \
  X(family_sectors, family_sectors, "generated sectors trained on at a time")                                   \
  X(family_redraw, family_redraw, "iterations between draws of new generated sectors")                          \
  X(family_eval_sectors, family_eval_sectors, "held-out generated sectors the best checkpoint is selected on")  \
  X(encoder, encoder, "paper (the N closest neighbours -> FC 32) | attention (over every observed neighbour)")  \
  X(enc_dim, enc_dim, "attention: the neighbour embedding's width")                                             \
  X(heads, heads, "attention: heads")                                                                           \
  X(head_dim, head_dim, "attention: width per head")                                                            \
  X(arrival_scales, arrival_scales,                                                                             \
    "train each sector at each of these inter-arrival multipliers too, e.g. "                                   \
    "1,0.8,0.6 (< 1: denser)")                                                                                  \
  X(select, select, "mean | worst: the best checkpoint by the mean over the sectors evaluated or by the worst") \
  X(select_tiebreak, select_tiebreak,                                                                           \
    "delay | fuel: among checkpoints of equal goals, the less late or the less fuel")                           \
  X(select_weight, select_weight,                                                                               \
    "goals the selection gives up per s late or kg of fuel per aircraft (0: a tiebreak only)")                  \
  X(keep_every, keep_every, "keep the policy every this many iterations as ckpt_<iteration>.bin (0: none)")     \
  X(uncertainty, uncertainty,                                                                                   \
    "the world trained in: exact | realistic | a JSON uncertainty block; [lo, hi] levels "                      \
    "are drawn per episode")                                                                                    \
  X(scenario_patch, scenario_patch,                                                                             \
    "JSON merge patch over every sector trained on, in scenario-file keys, e.g. "                               \
    "{\"reward\": {\"los_nm\": 4}}; --set scenario_patch.reward.los_nm=4 sets one")                             \
  X(eval_episodes, eval_episodes,                                                                               \
    "after training: fly the best checkpoint this many episodes beside rule and hold "                          \
    "(0: none)")                                                                                                \
  X(eval_seed, eval_seed, "the first seed of that evaluation")                                                  \
  X(shield, shield,                                                                                             \
    "train behind this shield: rule | cpa (\"\": none); the policy's action is learned, the shield's "          \
    "flown")                                                                                                    \
  X(shield_penalty, shield_penalty, "reward per action the shield replaces, subtracted (with shield)")

// the shield cfg.shield names (nullopt: none; throws core::InputError naming the key if unknown)
std::optional<kernels::Shield> training_shield(const TrainConfig& cfg);
// the settings a preset file names (experiments/NAME.json, embedded at build time); throws core::InputError
TrainConfig preset_config(const std::string& name);
nlohmann::json config_to_json(const TrainConfig& cfg);
// applies the keys of a JSON object onto cfg (unknown keys, wrong types and out-of-range values
// throw core::InputError naming `source` and the field); scenario_patch merges into cfg's.
// Keys of files written before issue 27 (eval_every, reward_delay_per_s, neighbours, ...) are read
// in today's terms.
void apply_config(TrainConfig& cfg, const nlohmann::json& j, const std::string& source);
// the same from a file's text (parse errors name the file, line and column)
void apply_config_json(TrainConfig& cfg, const std::string& json_text, const std::string& source);
// one setting from text, as --set KEY=VALUE and the flags give it: VALUE is JSON, or text for a
// string key; KEY may be scenario_patch.a.b (one key of the patch)
void apply_setting(TrainConfig& cfg, const std::string& key, const std::string& value, const std::string& source);
// an experiment file's settings: the preset its "preset" key names (default: "default"), then its keys
TrainConfig experiment_config(const nlohmann::json& file, const std::string& source);
// every key, in the order of AIRLANE_TRAIN_CONFIG_FIELDS, with its help text
struct ConfigKey {
  const char* key;
  const char* help;
};
const std::vector<ConfigKey>& config_keys();

}  // namespace airlane::train
