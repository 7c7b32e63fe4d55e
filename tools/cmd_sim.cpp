#include <fmt/format.h>

#include "core/scenario.hpp"
#include "core/threads.hpp"
#include "tools/commands.hpp"
#include "train/policy.hpp"

namespace airlane::tools {

void add_sim(CLI::App& app) {
  struct Opts {
    std::string scenario = "case1", policy = "rule", dump, dump_policy, impl = "simd", precision = "fp32", uncertainty,
                shield;
    int envs = 64, episodes = 4, threads = 0;
    uint64_t seed = 0;
    bool json = false, sample = false;
  };
  auto o = std::make_shared<Opts>();
  auto* c = app.add_subcommand("sim", "run episodes with a controller and print the episode metrics");
  c->add_option("--scenario", o->scenario, builtin_list() + " | FILE.json")->capture_default_str();
  c->add_option("--envs", o->envs, "sector instances run side by side")
      ->check(CLI::Range(1, 1 << 20))
      ->capture_default_str();
  c->add_option("--episodes", o->episodes, "episodes per instance")
      ->check(CLI::Range(1, 1 << 20))
      ->capture_default_str();
  c->add_option("--policy", o->policy, "hold | random | rule | a checkpoint or exported .safetensors file")
      ->capture_default_str();
  c->add_option("--seed", o->seed, "random seed")->capture_default_str();
  c->add_option("--threads", o->threads, "OpenMP threads (0 = all)")->capture_default_str();
  c->add_option("--dump", o->dump, "write the trajectory CSV here");
  c->add_option("--dump-policy", o->dump_policy,
                "with a checkpoint policy: write the network's exact inputs and outputs per aircraft per step");
  c->add_option("--impl", o->impl, "simd | scalar")->check(CLI::IsMember({"simd", "scalar"}))->capture_default_str();
  c->add_option("--precision", o->precision, "a checkpoint policy's products: fp32 | bf16 | eigen")
      ->check(CLI::IsMember({"fp32", "bf16", "eigen"}))
      ->capture_default_str();
  c->add_flag("--sample", o->sample, "a learned policy samples its actions (default: greedy arg-max)");
  add_uncertainty_option(c, o->uncertainty);
  add_shield_option(c, o->shield);
  c->add_flag("--json", o->json, "print the metrics as JSON");
  c->callback([o] {
    core::spread_threads(o->threads);  // core/threads.hpp: a busy machine
    auto [sec, ctl] =
        make_flight(o->policy, in_world(core::load_scenario(o->scenario), o->uncertainty), !o->sample, o->seed,
                    train::runnable(train::parse_net_impl(o->precision, "--precision")), o->shield);
    kernels::RunOptions ro;
    ro.envs = o->envs;
    ro.episodes = o->episodes;
    ro.seed = o->seed;
    ro.threads = o->threads;
    ro.impl = o->impl == "scalar" ? kernels::Impl::kScalar : kernels::Impl::kSimd;
    std::unique_ptr<TrajectoryDump> dump;
    if (!o->dump.empty() && writes_files()) dump = std::make_unique<TrajectoryDump>(o->dump, sec, o->episodes);
    std::unique_ptr<PolicyDump> pdump;
    if (!o->dump_policy.empty() && writes_files()) {
      train::PolicyController* pc = policy_controller(ctl.get());
      if (!pc) throw core::InputError("--dump-policy needs --policy CHECKPOINT");
      pdump = std::make_unique<PolicyDump>(o->dump_policy, sec, o->episodes, *pc);
    }
    kernels::StepHook hook = [&](const core::BatchState& b, const int32_t* a) {
      if (dump) dump->on_step(b, a);
      if (pdump) pdump->on_step(b);
    };
    auto eps = kernels::run_episodes(sec, *ctl, ro, hook);
    if (dump) dump->commit();
    if (pdump) pdump->commit();
    std::vector<ControllerResult> res = {{o->policy + (o->shield.empty() ? "" : " + shield " + o->shield), eps}};
    if (auto* sh = shield_of(ctl.get())) res[0].shield_rate = sh->rate();
    if (o->json) {
      fmt::print("{}\n", episode_json(sec, res));
    } else {
      fmt::print("scenario {}, {} instances x {} episodes, seed {}\n", sec.scenario.name, o->envs, o->episodes,
                 o->seed);
      fmt::print("{}", episode_table(sec, res));
    }
  });
}

}  // namespace airlane::tools
