// `airlane bench`: agent-steps per second of the scalar and the vectorized step on the same work
#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "core/scenario.hpp"
#include "tools/commands.hpp"
#include "bench/rates.hpp"

namespace airlane::tools {

void add_bench(CLI::App& app) {
  struct Opts {
    std::string scenario = "case1";
    int envs = 4096, threads = 2, steps = 400, reps = 3, batch = 4096;
    uint64_t seed = 1;
    bool json = false, no_learner = false;
  };
  auto o = std::make_shared<Opts>();
  auto* c = app.add_subcommand("bench", "agent-steps/s of the scalar and vectorized step (and the learner)");
  c->add_option("--scenario", o->scenario)->capture_default_str();
  c->add_option("--envs", o->envs, "sector instances")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  c->add_option("--threads", o->threads)->capture_default_str();
  c->add_option("--steps", o->steps, "decision steps per timed run, from reset")->capture_default_str();
  c->add_option("--reps", o->reps, "timed runs (the median is reported)")->capture_default_str();
  c->add_option("--batch", o->batch, "learner batch size")->capture_default_str();
  c->add_option("--seed", o->seed)->capture_default_str();
  c->add_flag("--no-learner", o->no_learner, "skip the network benchmarks");
  c->add_flag("--json", o->json, "print JSON");
  c->callback([o] {
    core::Sector sec = core::build_sector(core::load_scenario(o->scenario));
    auto simd = bench::measure_step(sec, o->envs, o->threads, kernels::Impl::kSimd, o->steps, o->reps, o->seed);
    auto scalar = bench::measure_step(sec, o->envs, o->threads, kernels::Impl::kScalar, o->steps, o->reps, o->seed);
    nlohmann::json j;
    j["scenario"] = sec.scenario.name;
    j["envs"] = o->envs;
    j["threads"] = o->threads;
    j["substep_s"] = sec.scenario.substep_s;
    j["decision_interval_s"] = sec.scenario.decision_interval_s;
    j["actions"] = "random";
    j["mean_aircraft_per_instance_step"] = simd.agent_steps_per_step;
    j["steps_per_rep"] = o->steps;
    j["reps"] = o->reps;
    j["step_scalar_agent_steps_per_s"] = scalar.agent_steps_per_s;
    j["step_simd_agent_steps_per_s"] = simd.agent_steps_per_s;
    j["simd_over_scalar"] = simd.agent_steps_per_s / scalar.agent_steps_per_s;
    if (!o->no_learner) {
      bench::LearnerRates lr = bench::measure_learner(sec, o->batch, o->threads, o->seed);
      j["learner_batch"] = o->batch;
      j["inference_samples_per_s"] = lr.inference_samples_per_s;
      j["update_samples_per_s"] = lr.update_samples_per_s;
    }
    if (o->json) {
      fmt::print("{}\n", j.dump(2));
      return;
    }
    fmt::print("scenario {}, {} instances x {} steps from reset, {} threads, {} s sub-steps, random actions, "
               "{:.1f} aircraft per instance-step (median of {})\n",
               sec.scenario.name, o->envs, o->steps, o->threads, sec.scenario.substep_s, simd.agent_steps_per_step, o->reps);
    fmt::print("  step scalar : {:>14.0f} agent-steps/s\n", scalar.agent_steps_per_s);
    fmt::print("  step simd   : {:>14.0f} agent-steps/s   ({:.2f}x scalar)\n", simd.agent_steps_per_s,
               simd.agent_steps_per_s / scalar.agent_steps_per_s);
    if (!o->no_learner) {
      fmt::print("  inference   : {:>14.0f} samples/s (batch {})\n", double(j["inference_samples_per_s"]), o->batch);
      fmt::print("  PPO update  : {:>14.0f} samples/s per epoch (forward + backward + Adam, batch {})\n",
                 double(j["update_samples_per_s"]), o->batch);
    }
  });
}

}  // namespace airlane::tools
