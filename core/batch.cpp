#include "core/batch.hpp"

#include <fmt/format.h>

#include <cstring>

#include "core/events.hpp"

namespace airlane::core {

void init_batch(BatchState& b, const Sector& sec, int n_env, uint64_t seed) {
  b.n_env = n_env;
  b.n_env_pad = (n_env + kEnvAlign - 1) / kEnvAlign * kEnvAlign;
  b.n_slot = sec.n_slot;
  b.n_route = sec.n_route();
  b.n_cp = int(sec.conflict_points.size());
  b.seed = seed;
  const std::size_t lanes = b.n_lanes(), P = b.n_env_pad;
#define AIRLANE_ALLOC(name) b.name.assign(lanes, 0);
  AIRLANE_SLOT_FLOAT_FIELDS(AIRLANE_ALLOC)
  AIRLANE_SLOT_INT_FIELDS(AIRLANE_ALLOC)
#undef AIRLANE_ALLOC
  b.closest.fill(std::numeric_limits<float>::infinity());
  b.obs.assign(lanes * sec.n_obs, 0.0f);
  b.nb_mask.assign(lanes * sec.scenario.neighbours, 0.0f);
  b.feat.assign(lanes * Sector::kOwnFeatures, 0.0f);
  b.sub_index.assign(P, 0.0f);
  b.episode.assign(P, 0);
  b.n_active.assign(P, 0);
  b.next_ac_id.assign(P, 0);
  b.episode_done.assign(P, 0);
  b.t_end_s.assign(P, 0.0);
  b.current.assign(P, EpisodeMetrics{});
  b.finished.assign(P, EpisodeMetrics{});
  b.los_cp_current.assign((b.n_cp + 1) * P, 0);
  b.los_cp_finished.assign((b.n_cp + 1) * P, 0);
  b.next_spawn_sub.assign(std::size_t(b.n_route) * P, std::numeric_limits<float>::infinity());
  b.next_spawn_t.assign(std::size_t(b.n_route) * P, 0.0);
  b.route_spawned.assign(std::size_t(b.n_route) * P, 0);
  b.pair_los.assign(std::size_t(b.n_slot) * b.n_slot * P, 0);
  for (int e = 0; e < n_env; ++e) reset_env(b, sec, e);
}

void reset_env(BatchState& b, const Sector& sec, int e) {
  const std::size_t P = b.n_env_pad;
  b.sub_index[e] = 0.0f;
  b.n_active[e] = 0;
  b.next_ac_id[e] = 0;
  b.current[e] = EpisodeMetrics{};
  for (int k = 0; k <= b.n_cp; ++k) b.los_cp_current[k * P + e] = 0;
  for (int s = 0; s < b.n_slot; ++s) {
    std::size_t i = b.slot_index(s, e);
    b.active[i] = b.conflicted[i] = b.pending_remove[i] = 0.0f;
  }
  for (std::size_t p = 0; p < std::size_t(b.n_slot) * b.n_slot; ++p) b.pair_los[p * P + e] = 0;
  // every route spawns its first aircraft at t = 0; routes are served in index order when the
  // episode's total runs out
  for (int r = 0; r < b.n_route; ++r) {
    b.next_spawn_sub[r * P + e] = 0.0f;
    b.next_spawn_t[r * P + e] = 0.0;
    b.route_spawned[r * P + e] = 0;
  }
  for (int r = 0; r < b.n_route; ++r) spawn_due(b, sec, e, r);
}

namespace {

// every array of the state, in one fixed order (the I/O field list); B is BatchState or const BatchState
template <class B, class F>
void for_each_array(B& b, F&& f) {
#define AIRLANE_VISIT(name) f(b.name);
  AIRLANE_SLOT_FLOAT_FIELDS(AIRLANE_VISIT)
  AIRLANE_SLOT_INT_FIELDS(AIRLANE_VISIT)
#undef AIRLANE_VISIT
  f(b.obs);
  f(b.nb_mask);
  f(b.feat);
  f(b.sub_index);
  f(b.episode);
  f(b.n_active);
  f(b.next_ac_id);
  f(b.episode_done);
  f(b.t_end_s);
  f(b.los_cp_current);
  f(b.los_cp_finished);
  f(b.next_spawn_sub);
  f(b.next_spawn_t);
  f(b.route_spawned);
  f(b.pair_los);
}

}  // namespace

std::string serialize_batch(const BatchState& b) {
  std::string out;
  auto put = [&](const void* p, std::size_t n) { out.append(static_cast<const char*>(p), n); };
  int32_t head[5] = {b.n_env, b.n_env_pad, b.n_slot, b.n_route, b.n_cp};
  put(head, sizeof head);
  put(&b.seed, sizeof b.seed);
  for_each_array(b, [&](auto& v) {
    uint64_t n = v.size();
    put(&n, 8);
    put(v.data(), n * sizeof(v[0]));
  });
  for (const auto* ms : {&b.current, &b.finished}) put(ms->data(), ms->size() * sizeof(EpisodeMetrics));
  return out;
}

void deserialize_batch(BatchState& b, const std::string& bytes) {
  std::size_t pos = 0;
  auto get = [&](void* p, std::size_t n) {
    if (pos + n > bytes.size()) throw std::runtime_error("environment state: truncated");
    std::memcpy(p, bytes.data() + pos, n);
    pos += n;
  };
  int32_t head[5];
  get(head, sizeof head);
  if (head[0] != b.n_env || head[1] != b.n_env_pad || head[2] != b.n_slot || head[3] != b.n_route || head[4] != b.n_cp) {
    throw std::runtime_error(fmt::format("environment state: {} instances x {} slots, expected {} x {}", head[0], head[2],
                                         b.n_env, b.n_slot));
  }
  get(&b.seed, sizeof b.seed);
  for_each_array(b, [&](auto& v) {
    uint64_t n;
    get(&n, 8);
    if (n != v.size()) throw std::runtime_error("environment state: array size mismatch");
    get(v.data(), n * sizeof(v[0]));
  });
  for (auto* ms : {&b.current, &b.finished}) get(ms->data(), ms->size() * sizeof(EpisodeMetrics));
  if (pos != bytes.size()) throw std::runtime_error("environment state: trailing bytes");
}

namespace {

template <class T>
void fnv(uint64_t& h, const T* p, std::size_t n) {
  const auto* c = reinterpret_cast<const unsigned char*>(p);
  for (std::size_t i = 0; i < n * sizeof(T); ++i) {
    h ^= c[i];
    h *= 1099511628211ull;
  }
}

}  // namespace

uint64_t hash_state(const BatchState& b) {
  uint64_t h = 1469598103934665603ull;
  // only the real instances: the hash must not depend on the padding
  for (int s = 0; s < b.n_slot; ++s) {
#define AIRLANE_HASH(name) fnv(h, b.name.data() + b.slot_index(s, 0), std::size_t(b.n_env));
    AIRLANE_SLOT_FLOAT_FIELDS(AIRLANE_HASH)
    AIRLANE_SLOT_INT_FIELDS(AIRLANE_HASH)
#undef AIRLANE_HASH
  }
  std::size_t per_slot = b.obs.size() / b.n_lanes();
  for (std::size_t f = 0; f < per_slot * b.n_slot; ++f) fnv(h, b.obs.data() + f * b.n_env_pad, std::size_t(b.n_env));
  fnv(h, b.sub_index.data(), std::size_t(b.n_env));
  fnv(h, b.episode.data(), std::size_t(b.n_env));
  fnv(h, b.n_active.data(), std::size_t(b.n_env));
  for (int e = 0; e < b.n_env; ++e) {
    const EpisodeMetrics& m = b.current[e];
    int32_t v[] = {m.spawned, m.goals, m.conflicted, m.exited, m.removed, m.los_pairs, m.spawn_delayed};
    fnv(h, v, 7);
    fnv(h, &m.delay_sum_s, 1);
  }
  return h;
}

std::string first_difference(const BatchState& a, const BatchState& b) {
  if (a.n_env != b.n_env || a.n_slot != b.n_slot) return "shape";
  for (int s = 0; s < a.n_slot; ++s) {
    for (int e = 0; e < a.n_env; ++e) {
      std::size_t i = a.slot_index(s, e), k = b.slot_index(s, e);
#define AIRLANE_CMP(name)                                                                      \
  if (std::memcmp(&a.name[i], &b.name[k], sizeof(a.name[i])) != 0)                             \
    return fmt::format(#name "[slot {}, env {}]: {} vs {}", s, e, double(a.name[i]), double(b.name[k]));
      AIRLANE_SLOT_FLOAT_FIELDS(AIRLANE_CMP)
      AIRLANE_SLOT_INT_FIELDS(AIRLANE_CMP)
#undef AIRLANE_CMP
      std::size_t nf = a.obs.size() / a.n_lanes();
      for (std::size_t f = 0; f < nf; ++f) {
        float va = a.obs[f * a.n_lanes() + i], vb = b.obs[f * b.n_lanes() + k];
        if (std::memcmp(&va, &vb, 4) != 0) return fmt::format("obs[{}][slot {}, env {}]: {} vs {}", f, s, e, va, vb);
      }
    }
  }
  for (int e = 0; e < a.n_env; ++e) {
    if (a.sub_index[e] != b.sub_index[e] || a.episode[e] != b.episode[e] || a.n_active[e] != b.n_active[e])
      return fmt::format("instance {} clock/episode/count", e);
    if (a.current[e].goals != b.current[e].goals || a.current[e].los_pairs != b.current[e].los_pairs ||
        a.current[e].delay_sum_s != b.current[e].delay_sum_s)
      return fmt::format("instance {} metrics", e);
  }
  return "";
}

}  // namespace airlane::core
