#include "kernels/runner.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace airlane::kernels {

std::vector<EpisodeRecord> run_episodes(const core::Sector& sec, Controller& ctl, const RunOptions& opt,
                                        const StepHook& hook) {
  core::BatchState b;
  kernels::init_batch(b, sec, opt.envs, opt.seed, opt.first_env);
  if (opt.los_events) b.los_log.resize(std::size_t(opt.envs));
  observe_all(b, sec, opt.impl);
  core::AlignedVec<int32_t> actions(b.n_lanes(), 1);
  std::vector<EpisodeRecord> out;
  std::vector<std::vector<Flight>> flights(std::size_t(opt.flights ? opt.envs : 0));
  int remaining = opt.envs;
  for (long t = 0; remaining > 0; ++t) {
    if (t >= opt.max_steps) throw std::runtime_error("episodes did not end within max_steps decision steps");
    ctl.act(b, sec, actions.data());
    step(b, sec, actions.data(), opt.impl, opt.threads);
    if (hook) hook(b, actions.data());
    for (int e = 0; e < int(flights.size()); ++e) {
      // departures of this step belong to the episode that ran at its start
      if (b.episode[e] - int(b.episode_done[e]) >= opt.episodes) continue;
      for (int s = 0; s < b.n_slot; ++s) {
        std::size_t i = b.slot_index(s, e);
        if (b.departed[i] == 0.0f) continue;
        int kind = b.n_kind_rows ? int(b.kind[i]) : 0;
        float fuel = sec.kinds[std::size_t(kind)].fuel_known ? b.dep_fuel[i] : std::numeric_limits<float>::quiet_NaN();
        flights[std::size_t(e)].push_back({b.dep_delay[i], fuel, b.dep_adv[i], kind});
      }
    }
    for (int e = 0; e < opt.envs; ++e) {
      if (!b.episode_done[e] || b.episode[e] > opt.episodes) continue;
      EpisodeRecord r;
      r.env = opt.first_env + e;
      r.episode = b.episode[e] - 1;
      r.m = b.finished[e];
      for (int k = 0; k <= b.n_cp; ++k) r.los_per_cp.push_back(b.los_cp_finished[std::size_t(k) * b.n_env_pad + e]);
      if (opt.flights) r.flights = std::move(flights[std::size_t(e)]), flights[std::size_t(e)].clear();
      if (opt.los_events) {
        // the events of the episode that ended (the new one's first sub-step has not run)
        auto& log = b.los_log[std::size_t(e)];
        auto next = std::stable_partition(log.begin(), log.end(),
                                          [&](const core::LosEvent& v) { return v.episode == r.episode; });
        r.los.assign(log.begin(), next);
        log.erase(log.begin(), next);
      }
      out.push_back(std::move(r));
      if (b.episode[e] == opt.episodes) --remaining;
    }
  }
  std::sort(out.begin(), out.end(),
            [](const auto& l, const auto& r) { return l.env != r.env ? l.env < r.env : l.episode < r.episode; });
  return out;
}

}  // namespace airlane::kernels
