#include <fmt/format.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "core/generate.hpp"
#include "core/scenario.hpp"
#include "core/threads.hpp"
#include "tools/commands.hpp"
#include "train/evaluate.hpp"

namespace airlane::tools {

namespace {

void eval_generated(train::Policy& pol, int sectors, int episodes, uint64_t seed, int threads, bool json) {
  core::Family fam;
  struct Row {
    std::string name;
    int aircraft;
    double goals[3], resolution[3], delay[3];
  };
  std::vector<Row> rows;
  for (int k = 0; k < sectors; ++k) {
    core::Sector sec = core::build_sector(
        train::observed_by(core::generate_scenario(fam, core::kFamilyReportSeed + uint64_t(k)), pol.shape()));
    Row r{sec.scenario.name, sec.scenario.aircraft_per_episode, {}, {}, {}};
    std::vector<kernels::EpisodeRecord> res[3] = {
        train::evaluate_policy(sec, pol, episodes, seed, true, threads),
        train::evaluate_baseline(sec, kernels::Baseline::kRule, episodes, seed, threads),
        train::evaluate_baseline(sec, kernels::Baseline::kHold, episodes, seed, threads)};
    for (int c = 0; c < 3; ++c) {
      double g = 0, sp = 0, d = 0;
      for (const auto& e : res[c]) g += e.m.goals, sp += e.m.spawned, d += e.m.mean_delay_s();
      r.goals[c] = g / double(res[c].size());
      r.resolution[c] = sp > 0 ? g / sp : 0;
      r.delay[c] = d / double(res[c].size());
    }
    rows.push_back(r);
  }
  const char* names[3] = {"learned", "rule", "hold"};
  double mean[3] = {}, worst[3] = {1, 1, 1}, mean_delay[3] = {};
  for (const auto& r : rows) {
    for (int c = 0; c < 3; ++c) {
      mean[c] += r.resolution[c] / double(rows.size());
      mean_delay[c] += r.delay[c] / double(rows.size());
      worst[c] = std::min(worst[c], r.resolution[c]);
    }
  }
  if (json) {
    nlohmann::json doc;
    for (const auto& r : rows) {
      nlohmann::json s = {{"sector", r.name}, {"aircraft", r.aircraft}};
      for (int c = 0; c < 3; ++c)
        s[names[c]] = {{"mean_goals", r.goals[c]}, {"resolution_rate", r.resolution[c]}, {"mean_delay_s", r.delay[c]}};
      doc["sectors"].push_back(s);
    }
    for (int c = 0; c < 3; ++c) {
      doc["summary"][names[c]] = {
          {"mean_resolution_rate", mean[c]}, {"worst_resolution_rate", worst[c]}, {"mean_delay_s", mean_delay[c]}};
    }
    fmt::print("{}\n", doc.dump(2));
    return;
  }
  fmt::print("{} held-out generated sectors, {} greedy episodes each, seed {}\n", rows.size(), episodes, seed);
  fmt::print("{:<22} {:>8} | {:>22} | {:>22} | {:>22}\n", "sector", "aircraft", "learned: goals (res.) delay",
             "rule: goals (res.) delay", "hold: goals (res.) delay");
  for (const auto& r : rows) {
    fmt::print("{:<22} {:>8}", r.name, r.aircraft);
    for (int c = 0; c < 3; ++c) fmt::print(" | {:>6.2f} ({:.4f}) {:>6.1f}", r.goals[c], r.resolution[c], r.delay[c]);
    fmt::print("\n");
  }
  fmt::print("{:<31}", "mean resolution / delay");
  for (int c = 0; c < 3; ++c) fmt::print(" | {:>13.4f} {:>8.1f}", mean[c], mean_delay[c]);
  fmt::print("\n{:<31}", "worst sector's resolution");
  for (int c = 0; c < 3; ++c) fmt::print(" | {:>22.4f}", worst[c]);
  fmt::print("\n");
}

}  // namespace

void add_eval(CLI::App& app) {
  struct Opts {
    std::string policy, scenario, precision = "fp32", uncertainty;
    std::vector<std::string> shields;
    int episodes = 200, threads = 0, generated = 0;
    uint64_t seed = 2024;
    bool json = false, sample = false, no_baselines = false;
  };
  auto o = std::make_shared<Opts>();
  auto* c = app.add_subcommand("eval", "the paper's Table 1 for a policy, beside the hold and rule baselines");
  c->add_option("--policy", o->policy, "checkpoint or exported .safetensors file")->required();
  c->add_option("--scenario", o->scenario, "scenario (default: the one it was trained on)");
  c->add_option("--episodes", o->episodes)->check(CLI::Range(1, 1 << 20))->capture_default_str();
  c->add_option("--seed", o->seed)->capture_default_str();
  c->add_option("--threads", o->threads);
  c->add_option("--precision", o->precision, "the network's products: fp32 | bf16 | eigen")
      ->check(CLI::IsMember({"fp32", "bf16", "eigen"}))
      ->capture_default_str();
  c->add_flag("--sample", o->sample, "sample actions from the policy (default: greedy arg-max)");
  c->add_flag("--no-baselines", o->no_baselines, "only the policy");
  c->add_flag("--json", o->json, "print JSON");
  add_uncertainty_option(c, o->uncertainty);
  c->add_option("--shield", o->shields,
                "rule | cpa: also the policy behind that shield (docs/model.md, \"Shield\"), as a row of its own; "
                "repeat for both");
  c->add_option("--generated", o->generated,
                "instead of one scenario: this many held-out sectors of the generated family (seeds 2e9 + k, never "
                "trained on), per-sector goals and resolution beside rule and hold, with the mean and the worst sector")
      ->check(CLI::Range(1, 10000));
  c->callback([o] {
    core::spread_threads(o->threads);  // core/threads.hpp: a busy machine
    auto lp =
        train::load_policy(o->policy, o->threads, train::runnable(train::parse_net_impl(o->precision, "--precision")));
    if (o->generated > 0) {
      eval_generated(*lp.policy, o->generated, o->episodes, o->seed, o->threads, o->json);
      return;
    }
    if (o->scenario.empty() && lp.scenario_json.empty()) {
      throw core::InputError(o->policy + ": does not say which scenario it was trained on; give --scenario");
    }
    core::Scenario sc = o->scenario.empty() ? core::parse_scenario(lp.scenario_json, o->policy + " (scenario)")
                                            : core::load_scenario(o->scenario);
    sc = in_world(std::move(sc), o->uncertainty);
    core::Sector sec = core::build_sector(train::observed_by(sc, lp.policy->shape()));
    std::string mode = o->sample ? "sampled" : "greedy";
    std::vector<ControllerResult> res = {
        {"learned (" + mode + ")",
         train::evaluate_policy(sec, *lp.policy, o->episodes, o->seed, !o->sample, o->threads)}};
    for (const std::string& shield : o->shields) {
      auto [ssec, sctl] = make_flight(o->policy, sc, !o->sample, o->seed,
                                      train::runnable(train::parse_net_impl(o->precision, "--precision")), shield);
      kernels::RunOptions ro;
      ro.envs = o->episodes;
      ro.episodes = 1;
      ro.seed = o->seed;
      ro.threads = o->threads;
      res.push_back(
          {"learned + shield " + shield, train::run_episodes_spread(ssec, *sctl, ro), shield_of(sctl.get())->rate()});
    }
    if (!o->no_baselines) {
      res.push_back(
          {"rule", train::evaluate_baseline(sec, kernels::Baseline::kRule, o->episodes, o->seed, o->threads)});
      res.push_back(
          {"hold", train::evaluate_baseline(sec, kernels::Baseline::kHold, o->episodes, o->seed, o->threads)});
    }
    if (o->json) {
      fmt::print("{}\n", episode_json(sec, res));
      return;
    }
    fmt::print("{} (trained on {}, iteration {}) on {}: {} episodes, seed {}, {} actions, world: {}\n", o->policy,
               lp.scenario_name, lp.iteration, sc.name, o->episodes, o->seed, mode, world_name(sc));
    fmt::print("{}", episode_table(sec, res));
  });
}

}  // namespace airlane::tools
