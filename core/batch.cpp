#include "core/batch.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <thread>

#include "core/error.hpp"

namespace airlane::core {

void reserve_scratch(BatchState& b, const Sector& sec, int threads) {
  const std::size_t pairs = sec.prune_pairs ? sec.los_pairs.size() * 3 : 0;
  while (int(b.scratch.size()) < threads) {
    b.scratch.push_back({std::vector<int32_t>(pairs), std::vector<uint8_t>(std::size_t(sec.n_slot), 0),
                         std::vector<int32_t>(2 * std::size_t(kStepBlockEnvs) * sec.grid_memory())});
  }
}

void allocate_batch(BatchState& b, const Sector& sec, int n_env, uint64_t seed, int first_env) {
  b.n_env = n_env;
  b.first_env = first_env;
  b.n_env_pad = padded_envs(n_env);
  b.n_slot = sec.n_slot;
  b.n_route = sec.n_route();
  b.n_cp = int(sec.conflict_points.size());
  b.n_obs = sec.n_obs;
  b.n_nb = sec.scenario.neighbours;
  b.seed = seed;
  const Uncertainty& u = sec.scenario.uncertainty;
  b.n_surv = u.surveillance() ? b.n_slot : 0;
  b.n_pilot = u.pilots() ? b.n_slot : 0;
  b.n_wind = u.wind() ? 1 : 0;
  b.n_unc = u.any() ? 1 : 0;
  b.n_watch = sec.watch_nm > 0 ? 1 : 0;
  b.n_watch_pairs = b.n_watch * b.n_slot * b.n_slot;
  b.n_kind_rows = sec.mixed ? b.n_slot : 0;
  const int n_slot = b.n_slot, n_route = b.n_route, n_cp = b.n_cp, n_obs = b.n_obs, n_nb = b.n_nb;
  const int n_surv = b.n_surv, n_pilot = b.n_pilot, n_wind = b.n_wind, n_unc = b.n_unc;
  const int n_watch = b.n_watch, n_watch_pairs = b.n_watch_pairs, n_kind_rows = b.n_kind_rows;
  constexpr int kOwnFeat = BatchState::kOwnFeat;
  const std::size_t P = b.n_env_pad;
  // each array on whole cache lines of one block (core/aligned.hpp)
  std::size_t total = 0;
#define AIRLANE_SIZE(type, name, rows, init) total += line_bytes(std::size_t(rows) * P * sizeof(type));
  AIRLANE_BATCH_ARRAYS(AIRLANE_SIZE)
#undef AIRLANE_SIZE
  std::shared_ptr<unsigned char> block = arena(total);
  std::size_t at = 0;
#define AIRLANE_PLACE(type, name, rows, init)                                           \
  b.name.place(reinterpret_cast<type*>(block.get() + at), std::size_t(rows) * P, init); \
  at += line_bytes(std::size_t(rows) * P * sizeof(type));
  AIRLANE_BATCH_ARRAYS(AIRLANE_PLACE)
#undef AIRLANE_PLACE
  b.arena = std::move(block);  // (the arrays have left the previous block, if any)
  (void)n_slot, (void)n_route, (void)n_cp, (void)n_obs, (void)n_nb, (void)kOwnFeat;
  (void)n_surv, (void)n_pilot, (void)n_wind, (void)n_unc, (void)n_watch, (void)n_watch_pairs, (void)n_kind_rows;
  b.scratch.clear();
  reserve_scratch(b, sec, int(std::max(1u, std::thread::hardware_concurrency())));
  b.current.assign(P, EpisodeMetrics{});
  b.finished.assign(P, EpisodeMetrics{});
}

namespace {

// calls f(name, array) for every array of the state in the list's order; B is (const) BatchState
template <class B, class F>
void for_each_array(B& b, F&& f) {
#define AIRLANE_VISIT(type, name, rows, init) f(#name, b.name);
  AIRLANE_BATCH_ARRAYS(AIRLANE_VISIT)
#undef AIRLANE_VISIT
}

// calls f(name, field_a, field_b) for every metric field of two records
template <class M, class F>
void for_each_metric(M& a, M& b, F&& f) {
#define AIRLANE_VISIT(type, name) f(#name, a.name, b.name);
  AIRLANE_METRIC_FIELDS(AIRLANE_VISIT)
#undef AIRLANE_VISIT
}

}  // namespace

std::string serialize_batch(const BatchState& b) {
  std::string out;
  auto put = [&](const void* p, std::size_t n) { out.append(static_cast<const char*>(p), n); };
  int32_t head[7] = {b.n_env, b.n_env_pad, b.n_slot, b.n_route, b.n_cp, b.n_obs, b.n_nb};
  put(head, sizeof head);
  put(&b.seed, sizeof b.seed);
  for_each_array(b, [&](const char*, auto& v) {
    if (v.size() == 0) return;  // a part of the world switched off: the format stays as without it
    uint64_t n = v.size();
    put(&n, 8);
    put(v.data(), n * sizeof(v[0]));
  });
  for (const auto* ms : {&b.current, &b.finished})
    for (const EpisodeMetrics& m : *ms) for_each_metric(m, m, [&](const char*, auto& x, auto&) { put(&x, sizeof x); });
  return out;
}

void deserialize_batch(BatchState& b, const std::string& bytes) {
  std::size_t pos = 0;
  auto get = [&](void* p, std::size_t n) {
    if (pos + n > bytes.size()) throw InputError("environment state: truncated");
    std::memcpy(p, bytes.data() + pos, n);
    pos += n;
  };
  int32_t head[7];
  get(head, sizeof head);
  if (head[0] != b.n_env || head[1] != b.n_env_pad || head[2] != b.n_slot || head[3] != b.n_route ||
      head[4] != b.n_cp || head[5] != b.n_obs || head[6] != b.n_nb) {
    throw InputError(fmt::format("environment state: {} instances x {} slots, expected {} x {}", head[0], head[2],
                                 b.n_env, b.n_slot));
  }
  get(&b.seed, sizeof b.seed);
  for_each_array(b, [&](const char* name, auto& v) {
    if (v.size() == 0) return;
    uint64_t n;
    get(&n, 8);
    if (n != v.size()) throw InputError(fmt::format("environment state: {}: array size mismatch", name));
    get(v.data(), n * sizeof(v[0]));
  });
  for (auto* ms : {&b.current, &b.finished})
    for (EpisodeMetrics& m : *ms) for_each_metric(m, m, [&](const char*, auto& x, auto&) { get(&x, sizeof x); });
  if (pos != bytes.size()) throw InputError("environment state: trailing bytes");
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
  const std::size_t P = b.n_env_pad, E = b.n_env;
  // only the real instances: the hash must not depend on the padding
  for_each_array(b, [&](const char*, auto& v) {
    for (std::size_t row = 0; row < v.size() / P; ++row) fnv(h, v.data() + row * P, E);
  });
  for (const auto* ms : {&b.current, &b.finished})
    for (std::size_t e = 0; e < E; ++e)
      for_each_metric((*ms)[e], (*ms)[e], [&](const char*, auto& x, auto&) { fnv(h, &x, 1); });
  return h;
}

void copy_instances(const BatchState& src, int src_off, BatchState& dst, int dst_off, int n) {
  if (src.n_slot != dst.n_slot || src.n_surv != dst.n_surv || src.n_pilot != dst.n_pilot || src.n_wind != dst.n_wind ||
      src.n_unc != dst.n_unc || src.n_watch != dst.n_watch || src.n_obs != dst.n_obs || src.n_route != dst.n_route ||
      src.n_cp != dst.n_cp || src_off + n > src.n_env || dst_off + n > dst.n_env || src_off < 0 || dst_off < 0) {
    throw InputError("environment state: instance blocks of different shapes");
  }
  auto copy = [&](const auto& vs, auto& vd) {
    const std::size_t rows = vs.size() / std::size_t(src.n_env_pad);
    for (std::size_t row = 0; row < rows; ++row)
      std::copy_n(vs.data() + row * src.n_env_pad + src_off, n, vd.data() + row * dst.n_env_pad + dst_off);
  };
#define AIRLANE_COPY(type, name, rows, init) copy(src.name, dst.name);
  AIRLANE_BATCH_ARRAYS(AIRLANE_COPY)
#undef AIRLANE_COPY
  std::copy_n(src.current.begin() + src_off, n, dst.current.begin() + dst_off);
  std::copy_n(src.finished.begin() + src_off, n, dst.finished.begin() + dst_off);
}

std::string first_difference(const BatchState& a, const BatchState& b, int n, int off) {
  if (n < 0) n = a.n_env;
  if (a.n_slot != b.n_slot || a.n_obs != b.n_obs || a.n_nb != b.n_nb || n > a.n_env || off + n > b.n_env)
    return "shape";
  std::string diff;
  auto cmp_arrays = [&](const char* name, const auto& va, const auto& vb) {
    if (!diff.empty()) return;
    const std::size_t rows = va.size() / std::size_t(a.n_env_pad);
    for (std::size_t row = 0; row < rows && diff.empty(); ++row) {
      for (int e = 0; e < n; ++e) {
        const auto& x = va[row * a.n_env_pad + e];
        const auto& y = vb[row * b.n_env_pad + e + off];
        if (std::memcmp(&x, &y, sizeof x) != 0) {
          diff = fmt::format("{}[row {}, env {}]: {} vs {}", name, row, e, double(x), double(y));
          break;
        }
      }
    }
  };
#define AIRLANE_CMP(type, name, rows, init) cmp_arrays(#name, a.name, b.name);
  AIRLANE_BATCH_ARRAYS(AIRLANE_CMP)
#undef AIRLANE_CMP
  if (!diff.empty()) return diff;
  for (int side = 0; side < 2; ++side) {
    const auto& ma = side == 0 ? a.current : a.finished;
    const auto& mb = side == 0 ? b.current : b.finished;
    for (int e = 0; e < n && diff.empty(); ++e) {
      for_each_metric(ma[e], mb[e + off], [&](const char* name, auto& x, auto& y) {
        if (diff.empty() && std::memcmp(&x, &y, sizeof x) != 0)
          diff =
              fmt::format("{}.{}[env {}]: {} vs {}", side == 0 ? "current" : "finished", name, e, double(x), double(y));
      });
    }
  }
  return diff;
}

}  // namespace airlane::core
