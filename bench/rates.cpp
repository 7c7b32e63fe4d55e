// The rates `airlane bench` reports: the step over whole episodes (scalar and vectorized, same
// work) and the network's inference and PPO update, each the median of several timed runs.
#include "bench/rates.hpp"

#include <algorithm>
#include <chrono>
#include <utility>
#include <vector>

#include "core/rng.hpp"
#include "kernels/control.hpp"
#include "kernels/step.hpp"
#include "train/evaluate.hpp"
#include "train/learner.hpp"

namespace airlane::bench {

using namespace train;

core::BatchState warmed(const core::Sector& sec, int envs, int threads, uint64_t seed, int warmup) {
  core::BatchState b;
  kernels::init_batch(b, sec, envs, seed);
  kernels::observe_all(b, sec, kernels::Impl::kSimd);
  core::AlignedVec<int32_t> actions(b.n_lanes(), 1);
  for (int t = 0; t < warmup; ++t) {
    kernels::random_actions(b, sec, actions.data());
    kernels::step(b, sec, actions.data(), kernels::Impl::kSimd, threads);
  }
  return b;
}

StepRate measure_step(const core::BatchState& from, const core::Sector& sec, int threads, kernels::Impl impl, int steps,
                      int reps) {
  core::AlignedVec<int32_t> actions(from.n_lanes(), 1);
  std::vector<std::pair<double, double>> runs;  // (rate, mean threads)
  double agents = 0;
  core::ThreadTuner tuner = from.step_threads;
  for (int r = 0; r < reps; ++r) {
    core::BatchState b = from;
    b.step_threads = tuner;  // what the runs before learned of the machine's load, as a long run keeps it
    double secs = 0, acted = 0, thread_steps = 0;
    for (int t = 0; t < steps; ++t) {
      kernels::random_actions(b, sec, actions.data());
      auto t0 = std::chrono::steady_clock::now();
      kernels::step(b, sec, actions.data(), impl, threads);
      secs += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      thread_steps += b.step_threads.running();
      for (int s = 0; s < b.n_slot; ++s)
        for (int e = 0; e < b.n_env; ++e) acted += b.acted[b.slot_index(s, e)];
    }
    runs.emplace_back(acted / secs, thread_steps / steps);
    tuner = b.step_threads;
    agents = acted;
  }
  std::sort(runs.begin(), runs.end());
  const auto& median = runs[runs.size() / 2];
  return {median.first, agents / (double(steps) * from.n_env), median.second};
}

// agent-steps/s over whole episodes: every run starts all instances from reset and steps them
// `steps` decision steps (about one case1 episode: ramp-up, full sector, ramp-down); the median
// over `reps` runs is reported. Actions come from the random policy, outside the timed region.
StepRate measure_step(const core::Sector& sec, int envs, int threads, kernels::Impl impl, int steps, int reps,
                      uint64_t seed, int warmup) {
  return measure_step(warmed(sec, envs, threads, seed, warmup), sec, threads, impl, steps, reps);
}

kernels::StageSeconds measure_stages(const core::BatchState& from, const core::Sector& sec, int threads,
                                     kernels::Impl impl, int steps) {
  core::BatchState b = from;
  core::AlignedVec<int32_t> actions(b.n_lanes(), 1);
  kernels::StageSeconds out;
  for (int t = 0; t < steps; ++t) {
    kernels::random_actions(b, sec, actions.data());
    kernels::step_timed(b, sec, actions.data(), impl, threads, out);
  }
  return out;
}

kernels::StageSeconds measure_stages(const core::Sector& sec, int envs, int threads, kernels::Impl impl, int steps,
                                     uint64_t seed, int warmup) {
  return measure_stages(warmed(sec, envs, threads, seed, warmup), sec, threads, impl, steps);
}

EpisodeRate measure_episodes(const core::Sector& sec, kernels::Controller& ctl, int envs, int threads, uint64_t seed) {
  core::Sector watched = sec;
  watched.watch_nm = sec.scenario.separation_nm + 2.0;
  watched.nmac_nm = 1.0;
  kernels::RunOptions ro;
  ro.envs = envs, ro.episodes = 1, ro.seed = seed, ro.threads = threads, ro.flights = false;
  double agent_steps = 0;
  auto t0 = std::chrono::steady_clock::now();
  kernels::run_episodes(watched, ctl, ro, [&](const core::BatchState& b, const int32_t*) {
    for (int e = 0; e < b.n_env; ++e) agent_steps += b.n_active[e];
  });
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {double(envs) / s, agent_steps / s};
}

LearnerRates measure_learner(const core::Sector& sec, int batch, int threads, uint64_t seed, NetImpl impl, int reps) {
  return measure_learner(shape_for(sec), batch, threads, seed, impl, reps);
}

LearnerRates measure_learner(const NetShape& shape, int batch, int threads, uint64_t seed, NetImpl impl, int reps) {
  Policy pol(shape, threads, impl);
  init_params(shape, pol.params.data(), seed);
  // a synthetic rollout of `batch` transitions with observation-like inputs in [-1, 1]
  Rollout ro;
  ro.reserve(std::size_t(batch), shape.inputs());
  ro.n = std::size_t(batch);
  for (std::size_t q = 0; q < ro.n; ++q) {
    for (int f = 0; f < shape.inputs(); ++f) {
      ro.obs[q * shape.inputs() + f] =
          float(2 * core::draw_uniform({seed, core::Stream::kBenchInputs}, 0, 0, q * 64 + f) - 1);
    }
    ro.action[q] = int32_t(q % 3);
    ro.logp[q] = -1.0986f;
    ro.value[q] = 0;
    ro.reward[q] = -0.05f;
    ro.next[q] = -1;
    ro.terminal[q] = 1;
    ro.boot[q] = 0;
    ro.shard[q] = int32_t(q * kDefaultShards / ro.n);  // contiguous blocks, as a training's instances
  }
  MatX<float> x(batch, shape.inputs()), out(batch, shape.outputs());
  for (int r = 0; r < batch; ++r)
    for (int f = 0; f < shape.inputs(); ++f) x(r, f) = ro.obs[std::size_t(r) * shape.inputs() + f];
  auto time = [](auto&& f) {
    auto t0 = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  std::vector<double> inf, upd;
  pol.infer(x, batch, out);  // warm-up
  for (int r = 0; r < reps; ++r) {
    inf.push_back(double(batch) * 10 / time([&] {
                    for (int k = 0; k < 10; ++k) pol.infer(x, batch, out);
                  }));
  }
  Learner learner(pol, seed, kDefaultShards);
  UpdateConfig cfg;
  cfg.epochs = 1;
  cfg.minibatch = batch;
  learner.update(ro, cfg, 1e-5f, 0.01f, 0);  // warm-up
  for (int r = 0; r < reps; ++r) {
    upd.push_back(double(batch) * 4 / time([&] {
                    for (int k = 0; k < 4; ++k) learner.update(ro, cfg, 1e-5f, 0.01f, k + 1);
                  }));
  }
  std::sort(inf.begin(), inf.end());
  std::sort(upd.begin(), upd.end());
  return {inf[inf.size() / 2], upd[upd.size() / 2]};
}

}  // namespace airlane::bench
