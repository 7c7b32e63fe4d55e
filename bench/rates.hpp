// The rates `airlane bench` reports (bench/rates.cpp).
#pragma once
#include <cstdint>

#include "core/sector.hpp"
#include "kernels/runner.hpp"
#include "kernels/step.hpp"
#include "train/policy.hpp"

namespace airlane::bench {

struct StepRate {
  double agent_steps_per_s = 0;
  double agent_steps_per_step = 0;
  double mean_threads = 0;  // threads the steps ran with, on average (core::ThreadTuner), median run
};

// where the vectorized step's time goes: one more run of measure_step's work with every stage
// timed (seconds summed over threads, so they add up to about threads x the step's wall time)
kernels::StageSeconds measure_stages(const core::Sector& sec, int envs, int threads, kernels::Impl impl, int steps,
                                     uint64_t seed, int warmup = 0);

// agent-steps/s over whole episodes: every run starts all instances from reset and steps them
// `steps` decision steps; the median over `reps` runs. Random actions, outside the timed region.
// warmup > 0: that many decision steps are flown untimed first (a sector measured full, not filling)
StepRate measure_step(const core::Sector& sec, int envs, int threads, kernels::Impl impl, int steps, int reps,
                      uint64_t seed, int warmup = 0);

// the state after reset and `warmup` decision steps of random actions (the vectorized step; any
// step gives the same state); the runs below from a copy of it
core::BatchState warmed(const core::Sector& sec, int envs, int threads, uint64_t seed, int warmup);
StepRate measure_step(const core::BatchState& from, const core::Sector& sec, int threads, kernels::Impl impl, int steps,
                      int reps);
kernels::StageSeconds measure_stages(const core::BatchState& from, const core::Sector& sec, int threads,
                                     kernels::Impl impl, int steps);

// FLOPs per sample of the paper's network (multiply-adds x 2): forward; forward + backward
inline constexpr double kForwardFlop = 154e3, kUpdateFlop = 458e3;

// whole episodes as `airlane safety` flies them (the watch on: pairs within the separation + 2 nm,
// NMAC at 1 nm): `envs` instances one episode each under the controller, timed from reset to the
// last episode's end; one run
struct EpisodeRate {
  double episodes_per_s = 0;
  double agent_steps_per_s = 0;
};
EpisodeRate measure_episodes(const core::Sector& sec, kernels::Controller& ctl, int envs, int threads, uint64_t seed);

struct LearnerRates {
  double inference_samples_per_s = 0;
  double update_samples_per_s = 0;  // forward + backward + Adam, one epoch
};

LearnerRates measure_learner(const core::Sector& sec, int batch, int threads, uint64_t seed, train::NetImpl impl,
                             int reps = 5);
// the same for any network (e.g. a preset's: train::shape_for(sector, config))
LearnerRates measure_learner(const train::NetShape& shape, int batch, int threads, uint64_t seed, train::NetImpl impl,
                             int reps = 5);

}  // namespace airlane::bench
