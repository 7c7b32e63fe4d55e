// Loading a trained policy and measuring it (greedy or sampled) over whole episodes
#pragma once
#include <memory>
#include <optional>
#include <string>

#include "core/sector.hpp"
#include "kernels/runner.hpp"
#include "train/comm.hpp"
#include "train/config.hpp"
#include "train/policy.hpp"

namespace airlane::train {

struct LoadedPolicy {
  std::unique_ptr<Policy> policy;
  std::string scenario_json;  // the scenario it was trained on
  std::string scenario_name;
  int64_t iteration = 0;
};

// the checkpoint's policy (its PARM weights), run with `impl`; under MPI rank 0 reads the file
LoadedPolicy load_policy(const std::string& checkpoint, int threads, NetImpl impl = NetImpl::kFp32);
// the network shape a sector's observations need (the paper's encoder)
NetShape shape_for(const core::Sector& sec);
// ... with the encoder the training settings ask for
NetShape shape_for(const core::Sector& sec, const TrainConfig& cfg);

// a learned policy decides how many neighbours it observes: sc with the count of `policy`
core::Scenario observed_by(core::Scenario sc, const NetShape& policy);

// kernels::run_episodes over the ranks of `comm`: each runs its block of the instances (their
// random-draw keys unchanged), every rank gets all records in (env, episode) order: the same
// numbers as one process. Every rank must call it.
std::vector<kernels::EpisodeRecord> run_episodes_spread(const core::Sector& sec, kernels::Controller& ctl,
                                                        kernels::RunOptions opt, const Comm& comm = Comm::world());

// `episodes` episodes, one per sector instance (spread over the ranks of an MPI run)
// (behind `shield` where given: its interventions per aircraft-decision into *shield_rate if not null)
std::vector<kernels::EpisodeRecord> evaluate_policy(const core::Sector& sec, Policy& pol, int episodes, uint64_t seed,
                                                    bool greedy, int threads,
                                                    std::optional<kernels::Shield> shield = std::nullopt,
                                                    double* shield_rate = nullptr);
std::vector<kernels::EpisodeRecord> evaluate_baseline(const core::Sector& sec, kernels::Baseline which, int episodes,
                                                      uint64_t seed, int threads);

}  // namespace airlane::train
