#include "train/evaluate.hpp"

#include <cstring>
#include <type_traits>

#include "core/io.hpp"
#include "core/scenario.hpp"
#include "train/checkpoint.hpp"
#include "train/export.hpp"

namespace airlane::train {

static_assert(std::is_trivially_copyable_v<core::EpisodeMetrics>, "episode metrics travel as bytes");
static_assert(std::is_trivially_copyable_v<kernels::Flight>, "flights travel as bytes");

static_assert(NetShape::kNbFeatures == core::Sector::kNeighbourFeatures);

NetShape shape_for(const core::Sector& sec) {
  NetShape s;
  s.own = sec.n_own;
  s.nb = core::Sector::kNeighbourFeatures * sec.scenario.neighbours;
  s.observation = sec.scenario.observation;
  return s;
}

NetShape shape_for(const core::Sector& sec, const TrainConfig& cfg) {
  NetShape s = shape_for(sec);
  s.encoder = parse_encoder(cfg.encoder, "encoder");
  if (s.encoder == Encoder::kAttention) {
    s.enc = cfg.enc_dim;
    s.heads = cfg.heads;
    s.head_dim = cfg.head_dim;
  }
  return s;
}

core::Scenario observed_by(core::Scenario sc, const NetShape& policy) {
  sc.neighbours = policy.neighbours();
  sc.observation = policy.observation;
  sc.observe_envelope = policy.own > core::Sector::kOwnFeatures;
  return sc;
}

LoadedPolicy load_policy(const std::string& path, int threads, NetImpl impl) {
  std::string bytes = Comm::world().read_file(path);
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

std::vector<kernels::EpisodeRecord> run_episodes_spread(const core::Sector& sec, kernels::Controller& ctl,
                                                        kernels::RunOptions opt, const Comm& comm) {
  if (comm.size() == 1) return kernels::run_episodes(sec, ctl, opt);
  const int lo = block_lo(opt.envs, comm.size(), comm.rank()), hi = block_lo(opt.envs, comm.size(), comm.rank() + 1);
  opt.first_env += lo;
  opt.envs = hi - lo;
  std::vector<kernels::EpisodeRecord> mine;
  if (opt.envs > 0) mine = kernels::run_episodes(sec, ctl, opt);
  std::string bytes;
  auto put = [&](const void* p, std::size_t n) { bytes.append(static_cast<const char*>(p), n); };
  for (const auto& r : mine) {
    int32_t head[4] = {r.env, r.episode, int32_t(r.los_per_cp.size()), int32_t(r.flights.size())};
    put(head, sizeof head);
    put(&r.m, sizeof r.m);
    put(r.los_per_cp.data(), sizeof(int) * r.los_per_cp.size());
    put(r.flights.data(), sizeof(kernels::Flight) * r.flights.size());
  }
  std::vector<kernels::EpisodeRecord> all;
  for (const std::string& b : comm.allgather_bytes(bytes)) {
    for (std::size_t pos = 0; pos < b.size();) {
      kernels::EpisodeRecord r;
      int32_t head[4];
      std::memcpy(head, b.data() + pos, sizeof head);
      pos += sizeof head;
      r.env = head[0], r.episode = head[1];
      std::memcpy(&r.m, b.data() + pos, sizeof r.m);
      pos += sizeof r.m;
      r.los_per_cp.resize(std::size_t(head[2]));
      std::memcpy(r.los_per_cp.data(), b.data() + pos, sizeof(int) * r.los_per_cp.size());
      pos += sizeof(int) * r.los_per_cp.size();
      r.flights.resize(std::size_t(head[3]));
      std::memcpy(r.flights.data(), b.data() + pos, sizeof(kernels::Flight) * r.flights.size());
      pos += sizeof(kernels::Flight) * r.flights.size();
      all.push_back(std::move(r));
    }
  }
  return all;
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
  return run_episodes_spread(sec, ctl, ro);
}

}  // namespace

std::vector<kernels::EpisodeRecord> evaluate_policy(const core::Sector& sec, Policy& pol, int episodes, uint64_t seed,
                                                    bool greedy, int threads, std::optional<kernels::Shield> shield,
                                                    double* shield_rate) {
  if (!shield) {
    PolicyController ctl(pol, greedy, seed);
    return one_episode_each(sec, ctl, episodes, seed, threads);
  }
  kernels::ShieldedController ctl(std::make_unique<PolicyController>(pol, greedy, seed), *shield);
  auto eps = one_episode_each(sec, ctl, episodes, seed, threads);
  if (shield_rate) *shield_rate = ctl.rate();
  return eps;
}

std::vector<kernels::EpisodeRecord> evaluate_baseline(const core::Sector& sec, kernels::Baseline which, int episodes,
                                                      uint64_t seed, int threads) {
  kernels::BaselineController ctl(which);
  return one_episode_each(sec, ctl, episodes, seed, threads);
}

}  // namespace airlane::train
