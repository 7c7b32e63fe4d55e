#include <fmt/format.h>

#include "core/scenario.hpp"
#include "tools/commands.hpp"
#include "train/evaluate.hpp"

namespace airlane::tools {

void add_eval(CLI::App& app) {
  struct Opts {
    std::string policy, scenario, precision = "fp32";
    int episodes = 200, threads = 0;
    uint64_t seed = 2024;
    bool json = false, sample = false, no_baselines = false;
  };
  auto o = std::make_shared<Opts>();
  auto* c = app.add_subcommand("eval", "the paper's Table 1 for a policy, beside the hold and rule baselines");
  c->add_option("--policy", o->policy, "checkpoint file")->required();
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
  c->callback([o] {
    auto lp = train::load_policy(o->policy, o->threads, train::parse_net_impl(o->precision));
    core::Scenario sc = o->scenario.empty() ? core::parse_scenario(lp.scenario_json, o->policy + " (scenario)")
                                            : core::load_scenario(o->scenario);
    core::Sector sec = core::build_sector(sc);
    if (train::shape_for(sec).nb != lp.policy->shape().nb) {
      throw core::InputError(fmt::format("{}: observes {} neighbour features, scenario {} gives {}", o->policy,
                                              lp.policy->shape().nb, sc.name, train::shape_for(sec).nb));
    }
    std::string mode = o->sample ? "sampled" : "greedy";
    std::vector<ControllerResult> res = {
        {"learned (" + mode + ")", train::evaluate_policy(sec, *lp.policy, o->episodes, o->seed, !o->sample, o->threads)}};
    if (!o->no_baselines) {
      res.push_back({"rule", train::evaluate_baseline(sec, kernels::Baseline::kRule, o->episodes, o->seed, o->threads)});
      res.push_back({"hold", train::evaluate_baseline(sec, kernels::Baseline::kHold, o->episodes, o->seed, o->threads)});
    }
    if (o->json) {
      fmt::print("{}\n", episode_json(sec, res));
      return;
    }
    fmt::print("{} (trained on {}, iteration {}) on {}: {} episodes, seed {}, {} actions\n", o->policy, lp.scenario_name,
               lp.iteration, sc.name, o->episodes, o->seed, mode);
    fmt::print("{}", episode_table(sec, res));
  });
}

}  // namespace airlane::tools
