#include "train/rollout.hpp"

#include <algorithm>

#include <omp.h>

#include "train/comm.hpp"

namespace airlane::train {

void Rollout::reserve(std::size_t cap, int inputs) {
  if (inputs != n_in) n = 0;  // another observation width: nothing stored stays meaningful
  n_in = inputs;
  const std::size_t w = std::size_t(inputs);
  (void)w;
#define AIRLANE_ROLLOUT_RESIZE(type, name, width) name.resize(cap*(width));
  AIRLANE_ROLLOUT_FIELDS(AIRLANE_ROLLOUT_RESIZE)
#undef AIRLANE_ROLLOUT_RESIZE
}

void append_rollout(Rollout& dst, const Rollout& src) {
  const std::size_t n = src.n, w = std::size_t(src.n_in);
  if (dst.capacity() < dst.n + n || dst.n_in != src.n_in)
    dst.reserve(std::max(dst.n + n, dst.capacity() * 2), src.n_in);
  const std::size_t at = dst.n;  // 0 when the width changed
#define AIRLANE_ROLLOUT_APPEND(type, name, width) \
  std::copy(src.name.begin(), src.name.begin() + n * (width), dst.name.begin() + at * (width));
  AIRLANE_ROLLOUT_FIELDS(AIRLANE_ROLLOUT_APPEND)
#undef AIRLANE_ROLLOUT_APPEND
  (void)w;
  for (std::size_t q = 0; q < n; ++q) dst.next[at + q] = src.next[q] < 0 ? -1 : int32_t(at) + src.next[q];
  dst.n = at + n;
}

int Placement::shard_of(int g) const {
  int s = 0;
  while (s + 1 < shards && block_lo(total, shards, s + 1) <= g) ++s;
  return s;
}

Collector::Collector(const core::Sector& sec, int envs, uint64_t seed, kernels::Impl impl, Placement place)
    : sec_(sec), seed_(seed), impl_(impl) {
  if (place.total == 0) place.total = envs;
  kernels::init_batch(env_, sec, envs, seed, place.first);
  for (int e = 0; e < envs; ++e) shard_.push_back(place.shard_of(place.first + e));
  kernels::observe_all(env_, sec, impl);
  last_.assign(env_.n_lanes(), -1);
  actions_.assign(env_.n_lanes(), 1);
}

void Collector::set_shield(kernels::Shield shield, float penalty) {
  shield_ = shield;
  shield_penalty_ = penalty;
  proposed_.assign(env_.n_lanes(), 1);
}

void Collector::collect(Policy& pol, int steps, Rollout& ro, std::vector<FinishedEpisode>& done) {
  core::BatchState& b = env_;
  const std::size_t SP = b.n_lanes();
  const int F = sec_.n_obs;
  std::size_t need = std::size_t(steps) * SP;
  if (ro.action.size() < need || ro.n_in != F) ro.reserve(need, F);
  ro.clear();
  std::fill(last_.begin(), last_.end(), -1);  // chains never cross rollouts
  std::vector<int32_t> cur(SP, -1);
  for (int t = 0; t < steps; ++t) {
    act_batch(pol, b, sec_, /*greedy=*/false, seed_, actions_.data(), ab_);
    if (shield_) {
      std::copy(actions_.data(), actions_.data() + env_.n_lanes(), proposed_.data());
      const int omp_before = omp_get_max_threads();  // the shield spreads instances over this many
      omp_set_num_threads(pol.threads());
      shield_interventions += kernels::shield_actions(*shield_, b, sec_, actions_.data());
      omp_set_num_threads(omp_before);
    }
    const int32_t* learned = shield_ ? proposed_.data() : actions_.data();
    std::copy(ab_.x.data(), ab_.x.data() + std::size_t(ab_.n) * F, ro.obs.data() + ro.n * F);  // rows, in order
    for (int a = 0; a < ab_.n; ++a) {
      std::size_t q = ro.n++;
      int32_t i = ab_.lane[a];
      ro.action[q] = learned[i];
      ro.logp[q] = ab_.logp[a];
      ro.value[q] = ab_.out(a, pol.shape().actions);
      ro.lane[q] = i;
      int e = int(std::size_t(i) % b.n_env_pad);
      ro.shard[q] = shard_[std::size_t(e)];
      ro.aircraft[q] =
          (uint64_t(b.first_env + e) << 40) | (uint64_t(uint32_t(b.episode[e])) << 20) | uint64_t(b.ac_id[i]);
      ro.next[q] = -1;
      ro.boot[q] = 0.0f;
      if (last_[i] >= 0) ro.next[last_[i]] = int32_t(q);  // the same aircraft, one step later
      cur[i] = int32_t(q);
    }
    kernels::step(b, sec_, actions_.data(), impl_, pol.threads());
    for (int a = 0; a < ab_.n; ++a) {
      int32_t i = ab_.lane[a];
      std::size_t q = std::size_t(cur[i]);
      ro.reward[q] = b.reward[i] - (learned[i] != actions_[i] ? shield_penalty_ : 0.0f);
      ro.terminal[q] = b.departed[i] != 0.0f;
      last_[i] = ro.terminal[q] ? -1 : int32_t(q);
    }
    agent_steps += ab_.n;
    for (int e = 0; e < b.n_env; ++e) {
      if (b.episode_done[e]) done.push_back({b.first_env + e, b.episode[e] - 1, b.finished[e]});
    }
  }
  // chains cut by the horizon: bootstrap from the critic at the next observation
  act_batch(pol, b, sec_, /*greedy=*/true, seed_, actions_.data(), ab_);
  for (int a = 0; a < ab_.n; ++a) {
    int32_t q = last_[ab_.lane[a]];
    if (q >= 0) ro.boot[q] = ab_.out(a, pol.shape().actions);
  }
}

}  // namespace airlane::train
