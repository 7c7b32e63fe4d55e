#include "train/evaluate.hpp"

#include "core/scenario.hpp"
#include "core/io.hpp"
#include "train/checkpoint.hpp"
#include "train/export.hpp"

namespace airlane::train {

NetShape shape_for(const core::Sector& sec) {
  NetShape s;
  s.own = core::Sector::kOwnFeatures;
  s.nb = core::Sector::kNeighbourFeatures * sec.scenario.neighbours;
  return s;
}

LoadedPolicy load_policy(const std::string& path, int threads, NetImpl impl) {
  std::string bytes = core::read_file(path);
  if (bytes.compare(0, 6, "ALCKPT") != 0) {  // not a checkpoint: an exported .safetensors policy
    SafetensorsPolicy st = parse_safetensors(bytes, path);
    LoadedPolicy lp;
    lp.policy = std::make_unique<Policy>(st.shape, threads, impl);
    lp.policy->params = st.params;
    lp.scenario_name = st.scenario_name;
    lp.scenario_json = st.scenario_json;
    if (lp.scenario_json.empty() && !st.scenario_name.empty()) {
      for (const auto& b : core::builtin_scenario_names())
        if (b == st.scenario_name) lp.scenario_json = core::scenario_to_json(core::load_scenario(b));
    }
    return lp;
  }
  Checkpoint ck = parse_checkpoint(bytes, path);
  LoadedPolicy lp;
  lp.policy = std::make_unique<Policy>(ck.meta.shape, threads, impl);
  lp.policy->params = ck.params;
  lp.scenario_json = ck.meta.scenario.dump();
  lp.scenario_name = ck.meta.scenario_name();
  lp.iteration = ck.meta.iteration;
  return lp;
}

namespace {

// one episode on each of `episodes` instances
std::vector<kernels::EpisodeRecord> one_episode_each(const core::Sector& sec, kernels::Controller& ctl, int episodes,
                                                     uint64_t seed, int threads) {
  kernels::RunOptions ro;
  ro.envs = episodes;
  ro.episodes = 1;
  ro.seed = seed;
  ro.threads = threads;
  return kernels::run_episodes(sec, ctl, ro);
}

}  // namespace

std::vector<kernels::EpisodeRecord> evaluate_policy(const core::Sector& sec, Policy& pol, int episodes, uint64_t seed,
                                                    bool greedy, int threads) {
  PolicyController ctl(pol, greedy, seed);
  return one_episode_each(sec, ctl, episodes, seed, threads);
}

std::vector<kernels::EpisodeRecord> evaluate_baseline(const core::Sector& sec, kernels::Baseline which, int episodes,
                                                      uint64_t seed, int threads) {
  kernels::BaselineController ctl(which);
  return one_episode_each(sec, ctl, episodes, seed, threads);
}

}  // namespace airlane::train
