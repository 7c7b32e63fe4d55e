// `airlane bench`: agent-steps per second of the scalar and the vectorized step on the same work
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <nlohmann/json.hpp>

#include "core/baselines.hpp"
#include "core/scenario.hpp"
#include "tools/commands.hpp"
#include "train/bench_learner.hpp"

namespace airlane::tools {

namespace {

struct StepRate {
  double agent_steps_per_s = 0;
  double agent_steps_per_step = 0;
};

// agent-steps/s over whole episodes: every run starts all instances from reset and steps them
// `steps` decision steps (about one case1 episode: ramp-up, full sector, ramp-down); the median
// over `reps` runs is reported. Actions come from the random policy, outside the timed region.
StepRate measure_step(const core::Sector& sec, int envs, int threads, kernels::Impl impl, int steps, int reps,
                      uint64_t seed) {
  core::BatchState b;
  core::AlignedVec<int32_t> actions;
  std::vector<double> rates;
  double agents = 0;
  for (int r = 0; r < reps; ++r) {
    core::init_batch(b, sec, envs, seed);
    kernels::observe_all(b, sec, impl);
    actions.assign(b.n_lanes(), 1);
    double secs = 0, acted = 0;
    for (int t = 0; t < steps; ++t) {
      core::random_actions(b, sec, actions.data());
      auto t0 = std::chrono::steady_clock::now();
      kernels::step(b, sec, actions.data(), impl, threads);
      secs += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      for (int s = 0; s < b.n_slot; ++s)
        for (int e = 0; e < b.n_env; ++e) acted += b.acted[b.slot_index(s, e)];
    }
    rates.push_back(acted / secs);
    agents = acted;
  }
  std::sort(rates.begin(), rates.end());
  return {rates[rates.size() / 2], agents / (double(steps) * envs)};
}

}  // namespace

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
    auto simd = measure_step(sec, o->envs, o->threads, kernels::Impl::kSimd, o->steps, o->reps, o->seed);
    auto scalar = measure_step(sec, o->envs, o->threads, kernels::Impl::kScalar, o->steps, o->reps, o->seed);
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
      train::LearnerRates lr = train::measure_learner(sec, o->batch, o->threads, o->seed);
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
