#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "core/atmosphere.hpp"
#include "core/io.hpp"
#include "tools/commands.hpp"
#include "train/policy.hpp"
#include "train/ppo.hpp"

namespace airlane::tools {

struct TrajectoryDump::Impl {
  core::OutputFile file;
  const core::Sector& sec;
  int max_episode;
  std::string buf;
  Impl(const std::string& path, const core::Sector& s, int m) : file(path), sec(s), max_episode(m) {}
};

TrajectoryDump::TrajectoryDump(const std::string& path, const core::Sector& sec, int max_episode)
    : impl_(std::make_shared<Impl>(path, sec, max_episode)) {
  impl_->buf = "env,episode,t_s,ac,route,along_nm,x_nm,y_nm,cas_kt,tas_kt,action,reward,los,closest_nm,conflicted\n";
}

void TrajectoryDump::on_step(const core::BatchState& b, const int32_t* actions) {
  const core::Sector& sec = impl_->sec;
  std::string& buf = impl_->buf;
  const double fl = sec.scenario.flight_level;
  for (int e = 0; e < b.n_env; ++e) {
    // the step that ended an episode belongs to the episode before the reset
    int episode = b.episode[e] - (b.episode_done[e] ? 1 : 0);
    if (episode >= impl_->max_episode) continue;
    for (int s = 0; s < b.n_slot; ++s) {
      std::size_t i = b.slot_index(s, e);
      if (b.acted[i] == 0.0f) continue;
      bool dep = b.departed[i] != 0.0f;
      double tas = dep ? b.dep_tas[i] : b.tas[i];
      fmt::format_to(std::back_inserter(buf),
                     "{},{},{:g},{},{},{:.4f},{:.4f},{:.4f},{:.3f},{:.3f},{},{:.6g},{},{:.4f},{}\n", e, episode,
                     b.t_end_s[e], dep ? b.dep_ac_id[i] : b.ac_id[i], sec.scenario.routes[sec.slot_route[s]].name,
                     dep ? b.dep_along[i] : b.along[i], dep ? b.dep_x[i] : b.x[i], dep ? b.dep_y[i] : b.y[i],
                     core::tas_to_cas_kt(tas, fl), tas, actions[i], b.reward[i], int(b.los_step[i]), b.closest[i],
                     int(dep ? b.dep_conflicted[i] : b.conflicted[i]));
    }
  }
  if (buf.size() > (1u << 20)) {
    impl_->file.write(buf);
    buf.clear();
  }
}

struct PolicyDump::Impl {
  core::OutputFile file;
  const core::Sector& sec;
  int max_episode;
  train::PolicyController& pc;
  std::string buf;
  Impl(const std::string& path, const core::Sector& s, int m, train::PolicyController& p)
      : file(path), sec(s), max_episode(m), pc(p) {}
};

PolicyDump::PolicyDump(const std::string& path, const core::Sector& sec, int max_episode, train::PolicyController& pc)
    : impl_(std::make_shared<Impl>(path, sec, max_episode, pc)) {
  std::string& h = impl_->buf;
  h = "env,episode,t_s,ac";
  for (int k = 0; k < sec.n_obs; ++k) h += fmt::format(",in_{}", k);
  h += ",p_0,p_1,p_2,value,precision\n";
}

// called after each step: the controller's latest batch is the decision taken at the step's start
void PolicyDump::on_step(const core::BatchState& b) {
  Impl& m = *impl_;
  const train::ActBatch& ab = m.pc.last;
  const char* precision = train::net_impl_name(m.pc.policy().impl());
  const double dt = m.sec.scenario.decision_interval_s;
  for (int a = 0; a < ab.n; ++a) {
    std::size_t i = std::size_t(ab.lane[a]);
    int e = int(i % b.n_env_pad);
    int episode = b.episode[e] - (b.episode_done[e] ? 1 : 0);
    if (episode >= m.max_episode) continue;
    int ac = b.departed[i] != 0.0f ? b.dep_ac_id[i] : b.ac_id[i];
    fmt::format_to(std::back_inserter(m.buf), "{},{},{:g},{}", e, episode, b.t_end_s[e] - dt, ac);
    for (int k = 0; k < m.sec.n_obs; ++k) fmt::format_to(std::back_inserter(m.buf), ",{:.7g}", ab.x(a, k));
    float z[3] = {ab.out(a, 0), ab.out(a, 1), ab.out(a, 2)}, lp[3];
    train::log_softmax(z, 3, lp);
    fmt::format_to(std::back_inserter(m.buf), ",{:.6g},{:.6g},{:.6g},{:.6g},{}\n", std::exp(lp[0]), std::exp(lp[1]),
                   std::exp(lp[2]), ab.out(a, 3), precision);
  }
  if (m.buf.size() > (1u << 20)) {
    m.file.write(m.buf);
    m.buf.clear();
  }
}

void PolicyDump::commit() {
  impl_->file.write(impl_->buf);
  impl_->buf.clear();
  impl_->file.commit();
}

void TrajectoryDump::commit() {
  impl_->file.write(impl_->buf);
  impl_->buf.clear();
  impl_->file.commit();
}

}  // namespace airlane::tools
