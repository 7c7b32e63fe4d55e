#include "train/evaluate.hpp"

#include <nlohmann/json.hpp>

#include "core/scenario.hpp"
#include "train/checkpoint.hpp"

namespace airlane::train {

NetShape shape_for(const core::Sector& sec) {
  NetShape s;
  s.own = core::Sector::kOwnFeatures;
  s.nb = core::Sector::kNeighbourFeatures * sec.scenario.neighbours;
  return s;
}

LoadedPolicy load_policy(const std::string& path, int threads) {
  Checkpoint ck = load_checkpoint(path);
  nlohmann::json conf;
  try {
    conf = nlohmann::json::parse(ck.conf_json);
  } catch (const std::exception& e) {
    throw CheckpointError(path + ": corrupted configuration section");
  }
  NetShape s;
  s.own = conf["shape"]["own"];
  s.nb = conf["shape"]["nb"];
  s.enc = conf["shape"]["enc"];
  s.hidden = conf["shape"]["hidden"];
  s.actions = conf["shape"]["actions"];
  LoadedPolicy lp;
  lp.policy = std::make_unique<Policy>(s, threads);
  if (lp.policy->params.size() != ck.params.size()) throw CheckpointError(path + ": parameter count does not match the shape");
  lp.policy->params = ck.params;
  lp.scenario_json = conf["scenario"].dump();
  lp.scenario_name = conf["scenario"]["name"];
  lp.iteration = conf["iteration"];
  return lp;
}

std::vector<kernels::EpisodeRecord> evaluate_policy(const core::Sector& sec, Policy& pol, int episodes, uint64_t seed,
                                                    bool greedy, int threads) {
  PolicyController ctl(pol, greedy, seed);
  kernels::RunOptions ro;
  ro.envs = episodes;
  ro.episodes = 1;
  ro.seed = seed;
  ro.threads = threads;
  return kernels::run_episodes(sec, ctl, ro);
}

std::vector<kernels::EpisodeRecord> evaluate_baseline(const core::Sector& sec, core::Baseline which, int episodes,
                                                      uint64_t seed, int threads) {
  kernels::BaselineController ctl(which);
  kernels::RunOptions ro;
  ro.envs = episodes;
  ro.episodes = 1;
  ro.seed = seed;
  ro.threads = threads;
  return kernels::run_episodes(sec, ctl, ro);
}

}  // namespace airlane::train
