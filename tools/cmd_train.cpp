#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/io.hpp"
#include "core/scenario.hpp"
#include "tools/commands.hpp"
#include "train/evaluate.hpp"
#include "train/trainer.hpp"

namespace airlane::tools {

namespace {

// flags that set one key of the scenario patch (docs/training.md): the common ones by name
struct PatchFlag {
  const char* names;
  const char* path;  // in the scenario file's keys
  const char* help;
};
constexpr PatchFlag kPatchFlags[] = {
    {"--neighbours", "neighbours", "scenario_patch.neighbours: the neighbours observed"},
    {"--observation", "observation",
     "scenario_patch.observation: paper | timing (each neighbour block also tells when the "
     "pair reaches the point they share)"},
    {"--reward-delay,--reward-delay-per-s", "reward.delay_per_s",
     "scenario_patch.reward.delay_per_s: reward per second of delay"},
    {"--reward-los-nm", "reward.los_nm",
     "scenario_patch.reward.los_nm: closer than this [nm] is rewarded as a loss of separation "
     "(above the separation: a safety buffer; goals and LOS still count at the separation)"},
};

// the flag of a config key, and any other name it keeps
std::string flag_names(const std::string& key) {
  std::string flag = "--" + key;
  std::replace(flag.begin(), flag.end(), '_', '-');
  if (key == "family") flag += ",--scenario-family";
  return flag;
}

}  // namespace

void add_train(CLI::App& app) {
  struct Opts {
    std::string config, out;
    std::vector<std::string> sets;
    std::map<std::string, std::vector<std::string>> keys;  // a config key's flag, as given
    std::vector<std::vector<std::string>> patches = std::vector<std::vector<std::string>>(std::size(kPatchFlags));
    bool resume = false, dry_run = false;
  };
  auto o = std::make_shared<Opts>();
  auto* c = app.add_subcommand("train", "train the shared actor-critic with PPO");
  c->footer(
      "Precedence: the preset < --experiment FILE < --set < the flags given. Every setting is a key of "
      "RUN/config.json and has a flag; docs/training.md.");
  c->add_option("--experiment,--config", o->config,
                "JSON file of settings (keys as in RUN/config.json, e.g. experiments/*.json); its \"preset\" key, if "
                "any, is the preset it starts from");
  c->add_option("--set", o->sets,
                "KEY=VALUE: one setting over the file (repeatable; VALUE as JSON, or text for a string "
                "key; KEY may be scenario_patch.a.b)");
  c->add_option("--out", o->out,
                "run directory (config, metrics.csv, checkpoints, curve.svg); required unless --dry-run");
  c->add_flag("--resume", o->resume, "continue the run in --out from its last checkpoint");
  c->add_flag("--dry-run", o->dry_run, "print the resolved settings as JSON and stop");
  for (const auto& k : train::config_keys()) {
    std::string help = k.help;
    if (std::string(k.key) == "scenario") help += ": " + builtin_list();
    auto* opt = c->add_option(flag_names(k.key), o->keys[k.key], help)->type_name("VALUE")->group("Settings");
    if (std::string(k.key) != "scenario") opt->expected(1);
  }
  for (std::size_t i = 0; i < std::size(kPatchFlags); ++i) {
    c->add_option(kPatchFlags[i].names, o->patches[i], kPatchFlags[i].help)
        ->type_name("VALUE")
        ->expected(1)
        ->group("Scenario patch");
  }
  c->callback([o] {
    // the preset < the experiment file < --set < the flags given
    nlohmann::json file = nlohmann::json::object();
    if (!o->config.empty()) {
      file = core::parse_json(core::read_file(o->config), o->config);
      if (!file.is_object()) throw core::InputError(o->config + ": (top level): expected a JSON object");
    }
    const auto& preset_flag = o->keys["preset"];
    if (!preset_flag.empty()) file["preset"] = preset_flag[0];
    train::TrainConfig cfg = train::experiment_config(file, o->config.empty() ? "--preset" : o->config);
    std::set<std::string> given;  // the keys set by --set or a flag
    for (const auto& kv : o->sets) {
      std::size_t eq = kv.find('=');
      if (eq == std::string::npos || eq == 0) throw core::InputError("--set: expected KEY=VALUE, got \"" + kv + "\"");
      std::string key = kv.substr(0, eq);
      train::apply_setting(cfg, key, kv.substr(eq + 1), "--set " + key);
      given.insert(key);
    }
    for (const auto& k : train::config_keys()) {
      const auto& values = o->keys[k.key];
      if (values.empty() || std::string(k.key) == "preset") continue;
      std::string flag = flag_names(k.key).substr(0, flag_names(k.key).find(','));
      std::string value =
          values[0];  // one value (CLI11 refuses more), but --scenario A --scenario B: one policy over both
      for (std::size_t i = 1; i < values.size(); ++i) value += "," + values[i];
      train::apply_setting(cfg, k.key, value, flag);
      given.insert(k.key);
    }
    for (std::size_t i = 0; i < std::size(kPatchFlags); ++i) {
      const auto& values = o->patches[i];
      std::string flag = std::string(kPatchFlags[i].names).substr(0, std::string(kPatchFlags[i].names).find(','));
      if (!values.empty())
        train::apply_setting(cfg, std::string("scenario_patch.") + kPatchFlags[i].path, values[0], flag);
    }
    if (!cfg.family_file.empty() && cfg.family.empty())
      throw core::InputError("--family-file: expected --family generated with it");
    // both limits are honoured, whichever comes first; --iterations given where neither the file nor
    // a flag sets max_minutes lifts the preset's clock
    if (given.count("iterations") && !given.count("max_minutes") && !file.contains("max_minutes") &&
        cfg.iterations > 0) {
      cfg.max_minutes = 0;
    }
    if (cfg.iterations == 0 && cfg.max_minutes <= 0) {
      throw core::InputError("--iterations, --max-minutes: expected at least one limit (0 is none)");
    }
    if (!o->dry_run && o->out.empty()) throw core::InputError("--out: expected the run directory");
    if (o->dry_run) {
      fmt::print("{}\n", train::config_to_json(cfg).dump(2));
      return;
    }
    train::TrainResult r = train::run_training(cfg, o->out, o->resume);
    g_exit_code = r.exit_code;
    if (r.exit_code != 0 || cfg.eval_episodes <= 0) return;
    // the paper's Table 1 for the best checkpoint, beside the baselines, on each sector trained on
    // (a family run: on the built-in sectors, none of which it trained on)
    auto lp = train::load_policy(r.best_checkpoint, cfg.threads);
    const uint64_t eval_seed = cfg.eval_seed;
    const int episodes = cfg.eval_episodes;
    std::vector<std::string> names;
    if (cfg.family.empty()) {
      std::stringstream ss(cfg.scenario);
      for (std::string n; std::getline(ss, n, ',');) names.push_back(n);
    } else {
      // (not the sectors that need the neighbour grid, uam-dense-xl: 4,800 flights an episode, a
      // benchmark of the step; `airlane eval` scores a policy there)
      for (const auto& n : core::builtin_scenario_names())
        if (core::build_sector(core::load_scenario(n)).n_slot < core::Sector::kGridSlots) names.push_back(n);
    }
    nlohmann::json all = nlohmann::json::object();
    for (const auto& name : names) {
      core::Scenario sc = train::as_trained(core::load_scenario(name), cfg);
      core::Sector sec = core::build_sector(train::observed_by(sc, lp.policy->shape()));
      std::vector<ControllerResult> res = {
          {"learned (greedy)", train::evaluate_policy(sec, *lp.policy, episodes, eval_seed, true, cfg.threads)},
          {"rule", train::evaluate_baseline(sec, kernels::Baseline::kRule, episodes, eval_seed, cfg.threads)},
          {"hold", train::evaluate_baseline(sec, kernels::Baseline::kHold, episodes, eval_seed, cfg.threads)}};
      if (auto shield = train::training_shield(cfg)) {  // trained behind a shield: flown behind it too
        ControllerResult shielded{"learned (greedy) + shield " + cfg.shield, {}};
        shielded.episodes = train::evaluate_policy(sec, *lp.policy, episodes, eval_seed, true, cfg.threads, shield,
                                                   &shielded.shield_rate);
        res.insert(res.begin() + 1, std::move(shielded));
      }
      fmt::print(
          "\nevaluation of {} (iteration {}, reached after {:.1f} s of training) on {}, {} episodes, seed {}, world: "
          "{}\n",
          r.best_checkpoint, lp.iteration, r.seconds_to_best, sec.scenario.name, episodes, eval_seed,
          world_name(sec.scenario));
      fmt::print("{}", episode_table(sec, res));
      all[sec.scenario.name] = nlohmann::json::parse(episode_json(sec, res));
    }
    // one sector: its table as before; several: keyed by sector
    std::string text = names.size() == 1 ? all.begin()->dump(2) : all.dump(2);
    write_output(o->out + "/eval.json", text + "\n");
  });
}

}  // namespace airlane::tools
