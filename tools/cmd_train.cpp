#include <fmt/format.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "core/io.hpp"
#include "core/scenario.hpp"
#include "tools/commands.hpp"
#include "train/evaluate.hpp"
#include "train/trainer.hpp"

namespace airlane::tools {

void add_train(CLI::App& app) {
  struct Opts {
    std::string preset = "default", config, out, precision, init, family, family_file, encoder, arrival_scales, observation, select, uncertainty;
    std::vector<std::string> scenarios, sets;
    int envs = 0, threads = 0, shards = 0, eval_episodes = 0, neighbours = 0;
    int64_t iterations = -1;
    double max_minutes = -1, reward_delay = -1, reward_los = -1;
    uint64_t seed = 1;
    bool resume = false, dry_run = false;
  };
  auto o = std::make_shared<Opts>();
  auto* c = app.add_subcommand("train", "train the shared actor-critic with PPO");
  c->add_option("--scenario", o->scenarios,
                 builtin_list() + " | FILE.json (default: case1); repeat it to train "
                 "one policy across several sectors");
  c->add_option("--scenario-family", o->family, "generated: train across sectors drawn from the family")
      ->check(CLI::IsMember({"generated"}));
  c->add_option("--family", o->family_file, "family file for --scenario-family (default: the documented family)");
  auto* preset_opt = c->add_option("--preset", o->preset, "default = timing (attention over 8 neighbours, the timing observation, the delay term 0.001, bf16: the "
                "best measured) | mlp (the paper's network, tuned for wall clock) | paper (the paper's hyperparameters)")->capture_default_str();
  c->add_option("--experiment,--config", o->config,
                "JSON file of training settings (keys as in RUN/config.json); its \"preset\" key, if any, is the preset it "
                "starts from. Precedence: preset < this file < --set < the flags given");
  std::string keys;
#define AIRLANE_KEY(key, member) keys += std::string(keys.empty() ? "" : ", ") + #key;
  AIRLANE_TRAIN_CONFIG_FIELDS(AIRLANE_KEY)
#undef AIRLANE_KEY
  c->add_option("--set", o->sets, "KEY=VALUE: one training setting over the file (repeatable; VALUE as JSON, or text "
                                  "for a string key). Keys: " + keys);
  c->add_option("--envs", o->envs, "sector instances (default: the preset's)");
  c->add_option("--threads", o->threads, "threads (0 = all; under mpirun: per rank, default the cores of its host / its ranks there)");
  c->add_option("--shards", o->shards,
                "the update's reduction units (default 8, at most --envs): one seed and shard count give the same "
                "weights on any ranks x threads");
  c->add_option("--precision", o->precision, "the network's products: fp32 (oneDNN, default) | bf16 | eigen (reference)")
      ->check(CLI::IsMember({"fp32", "bf16", "eigen"}));
  c->add_option("--encoder", o->encoder,
                "paper (the N closest neighbours -> FC 32, default) | attention (over every observed neighbour; "
                "widths: config keys enc_dim, heads, head_dim)")
      ->check(CLI::IsMember({"paper", "attention"}));
  c->add_option("--neighbours", o->neighbours, "neighbours observed (default: the scenario's, 3 in the built-in ones)")
      ->check(CLI::Range(1, core::Sector::kMaxNeighbours));
  c->add_option("--observation", o->observation,
                "paper (default: the scenario's) | timing (each neighbour block also tells when the pair reaches the "
                "point they share, README \"Observation\")")
      ->check(CLI::IsMember({"paper", "timing"}));
  auto* seed_opt = c->add_option("--seed", o->seed, "random seed (default: the config's, else 1)");
  c->add_option("--iterations", o->iterations, "iterations in total (0 = no limit; default: until --max-minutes)");
  c->add_option("--max-minutes", o->max_minutes,
                "wall-clock budget (0 = no limit; default: the preset's 15, none when --iterations is given alone); with "
                "both, training stops at whichever comes first");
  c->add_option("--out", o->out, "run directory (config, metrics.csv, checkpoints, curve.svg); required unless --dry-run");
  c->add_option("--reward-delay", o->reward_delay,
                "reward per second of delay (the config key reward_delay_per_s; 0 = the scenario's, the paper's: none)")
      ->check(CLI::Range(0.0, 1.0));
  c->add_option("--reward-los-nm", o->reward_los,
                "closer than this [nm] is rewarded as a loss of separation (the config key reward_los_nm; 0 = the "
                "scenario's, 3): above the separation it trains a safety buffer, goals and LOS still count at the separation")
      ->check(CLI::Range(0.0, 1000.0));
  c->add_option("--arrival-scales", o->arrival_scales,
                "train each sector at each of these inter-arrival multipliers too, e.g. 1,0.8,0.6,0.5 (< 1: denser; "
                "the config key arrival_scales)");
  c->add_option("--select", o->select,
                "mean (default) | worst: the best checkpoint by the mean over the sectors evaluated (arrival "
                "scales, several sectors, held-out generated ones) or by the worst of them")
      ->check(CLI::IsMember({"mean", "worst"}));
  c->add_option("--uncertainty", o->uncertainty,
                "the world trained in (config key uncertainty): exact | realistic | a JSON object of the scenario's "
                "uncertainty block; [lo, hi] levels are drawn per episode (docs/model.md, \"Uncertainty\")");
  c->add_option("--init", o->init, "warm start from this checkpoint's policy (e.g. fine-tune a generalist)");
  c->add_flag("--resume", o->resume, "continue the run in --out from its last checkpoint");
  c->add_flag("--dry-run", o->dry_run, "print the resolved settings (preset, file, --set, flags) as JSON and stop");
  c->add_option("--eval-episodes", o->eval_episodes,
                "after training: evaluate the best checkpoint over this many episodes, with the baselines");
  c->callback([o, seed_opt, preset_opt] {
    // preset < experiment file < --set < the flags given
    nlohmann::json file;
    if (!o->config.empty()) {
      file = core::parse_json(core::read_file(o->config), o->config);
      if (!file.is_object()) throw core::InputError(o->config + ": (top level): expected a JSON object");
    }
    std::string preset = o->preset;
    if (preset_opt->count() == 0 && file.contains("preset") && file["preset"].is_string()) preset = file["preset"];
    train::TrainConfig cfg = train::preset_config(preset);
    bool minutes_set = file.contains("max_minutes");
    if (!o->config.empty()) train::apply_config(cfg, file, o->config);
    cfg.preset = preset;
    for (const auto& kv : o->sets) {
      std::size_t eq = kv.find('=');
      if (eq == std::string::npos || eq == 0) throw core::InputError("--set: expected KEY=VALUE, got \"" + kv + "\"");
      std::string key = kv.substr(0, eq), text = kv.substr(eq + 1);
      nlohmann::json v = nlohmann::json::parse(text, nullptr, false);
      if (v.is_discarded()) v = text;  // a bare word is a string
      nlohmann::json one = {{key, v}};
      // a string key given a number-looking value (e.g. scenario=3) stays a string
      train::TrainConfig probe = cfg;
      try {
        train::apply_config(probe, one, "--set " + key);
      } catch (const core::InputError&) {
        if (!v.is_string()) one[key] = text;
        train::apply_config(probe, one, "--set " + key);
      }
      cfg = probe;
      minutes_set = minutes_set || key == "max_minutes";
    }
    if (!o->scenarios.empty()) {
      cfg.scenario.clear();
      for (const auto& s : o->scenarios) cfg.scenario += (cfg.scenario.empty() ? "" : ",") + s;
    }
    if (!o->family.empty()) cfg.family = o->family;
    if (!o->family_file.empty()) cfg.family_file = o->family_file;
    if (!cfg.family_file.empty() && cfg.family.empty()) throw core::InputError("--family: expected --scenario-family generated with it");
    if (o->envs > 0) cfg.envs = o->envs;
    if (o->threads > 0) cfg.threads = o->threads;
    if (o->shards > 0) cfg.shards = o->shards;
    if (!o->precision.empty()) cfg.precision = o->precision;
    if (!o->encoder.empty()) cfg.encoder = o->encoder;
    if (o->neighbours > 0) cfg.neighbours = o->neighbours;
    if (!o->observation.empty()) cfg.observation = o->observation;
    if (seed_opt->count() > 0) cfg.seed = o->seed;  // a flag given overrides the config file
    // both limits are honoured, whichever comes first; --iterations alone lifts the preset's clock
    if (o->iterations >= 0) cfg.iterations = o->iterations;
    if (o->max_minutes >= 0) cfg.max_minutes = o->max_minutes;
    else if (o->iterations > 0 && !minutes_set) cfg.max_minutes = 0;
    if (cfg.iterations == 0 && cfg.max_minutes <= 0) {
      throw core::InputError("--iterations, --max-minutes: expected at least one limit (0 is none)");
    }
    if (o->reward_delay >= 0) cfg.reward_delay_per_s = o->reward_delay;
    if (o->reward_los >= 0) cfg.reward_los_nm = o->reward_los;
    if (!o->init.empty()) cfg.init = o->init;
    if (!o->select.empty()) cfg.select = o->select;
    if (!o->uncertainty.empty()) cfg.uncertainty = o->uncertainty;
    if (!o->arrival_scales.empty()) {
      core::parse_arrival_scales(o->arrival_scales, "--arrival-scales");
      cfg.arrival_scales = o->arrival_scales;
    }
    if (!o->dry_run && o->out.empty()) throw core::InputError("--out: expected the run directory");
    if (o->dry_run) {
      fmt::print("{}\n", train::config_to_json(cfg).dump(2));
      return;
    }
    train::TrainResult r = train::run_training(cfg, o->out, o->resume);
    g_exit_code = r.exit_code;
    if (r.exit_code != 0 || o->eval_episodes <= 0) return;
    // the paper's Table 1 for the best checkpoint, beside the baselines, on each sector trained on
    // (a family run: on the built-in sectors, none of which it trained on)
    auto lp = train::load_policy(r.best_checkpoint, cfg.threads);
    uint64_t eval_seed = 2024;
    std::vector<std::string> names;
    if (cfg.family.empty()) {
      std::stringstream ss(cfg.scenario);
      for (std::string n; std::getline(ss, n, ',');) names.push_back(n);
    } else {
      names = core::builtin_scenario_names();
    }
    nlohmann::json all = nlohmann::json::object();
    for (const auto& name : names) {
      core::Scenario sc = core::load_scenario(name);
      if (!cfg.uncertainty.empty()) sc = core::patch_uncertainty(std::move(sc), cfg.uncertainty, "uncertainty");
      core::Sector sec = core::build_sector(train::observed_by(sc, lp.policy->shape()));
      std::vector<ControllerResult> res = {
          {"learned (greedy)", train::evaluate_policy(sec, *lp.policy, o->eval_episodes, eval_seed, true, cfg.threads)},
          {"rule", train::evaluate_baseline(sec, kernels::Baseline::kRule, o->eval_episodes, eval_seed, cfg.threads)},
          {"hold", train::evaluate_baseline(sec, kernels::Baseline::kHold, o->eval_episodes, eval_seed, cfg.threads)}};
      fmt::print("\nevaluation of {} (iteration {}, reached after {:.1f} s of training) on {}, {} episodes, seed {}, world: {}\n",
                 r.best_checkpoint, lp.iteration, r.seconds_to_best, sec.scenario.name, o->eval_episodes, eval_seed,
                 world_name(sec.scenario));
      fmt::print("{}", episode_table(sec, res));
      all[sec.scenario.name] = nlohmann::json::parse(episode_json(sec, res));
    }
    // one sector: its table as before; several: keyed by sector
    std::string text = names.size() == 1 ? all.begin()->dump(2) : all.dump(2);
    core::write_file_atomic(o->out + "/eval.json", text + "\n");
  });
}

}  // namespace airlane::tools
