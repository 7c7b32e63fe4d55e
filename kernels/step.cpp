#include "kernels/step.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "core/events.hpp"
#include "kernels/simd.hpp"

namespace airlane::kernels {

namespace {

using core::BatchState;
using core::Sector;

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int kMaxNeighbours = 8;

template <class T>
constexpr int kW = Lanes<T>::kWidth;

template <class T>
T ld(const core::AlignedVec<float>& v, std::size_t i) {
  return Lanes<T>::load(v.data() + i);
}
template <class T>
void st(core::AlignedVec<float>& v, std::size_t i, T x) {
  Lanes<T>::store(v.data() + i, x);
}

inline float load_action(const int32_t* a, float) { return float(*a); }
#ifndef AIRLANE_NO_SIMD
inline VF load_action(const int32_t* a, VF) { return xsimd::batch_cast<float>(VI::load_unaligned(a)); }
#endif

// which slots hold an aircraft in some instance of the block (lets whole slots be skipped)
template <class T>
void slots_in_use(const BatchState& b, Block blk, std::array<bool, Sector::kMaxSlots>& used) {
  const T one(1.0f);
  for (int s = 0; s < b.n_slot; ++s) {
    bool any_active = false;
    for (int e = blk.e0; e < blk.e1; e += kW<T>) any_active = any_active || any(ld<T>(b.active, b.slot_index(s, e)) == one);
    used[s] = any_active;
  }
}

template <class T>
void begin_step_t(BatchState& b, const Sector& sec, const int32_t* actions, Block blk) {
  const T tmin(float(sec.tas_min_kt)), tmax(float(sec.tas_max_kt)), zero(0.0f), one(1.0f), two(2.0f);
  for (int s = 0; s < b.n_slot; ++s) {
    for (int e = blk.e0; e < blk.e1; e += kW<T>) {
      std::size_t i = b.slot_index(s, e);
      T act = ld<T>(b.active, i);
      st<T>(b.acted, i, act);
      st<T>(b.departed, i, zero);
      st<T>(b.fresh, i, zero);
      st<T>(b.los_step, i, zero);
      st<T>(b.reward, i, zero);
      st<T>(b.closest, i, T(kInf));
      // the action sets the commanded speed; hold = the TAS flown now (constant level, so CAS too)
      T a = load_action(actions + i, T());
      T tas = ld<T>(b.tas, i);
      T cmd = select(a == zero, tmin, select(a == two, tmax, tas));
      st<T>(b.tas_cmd, i, select(act == one, cmd, ld<T>(b.tas_cmd, i)));
    }
  }
  for (int e = blk.e0; e < blk.e1; ++e) b.episode_done[e] = 0;
}

template <class T>
void kinematics_t(BatchState& b, const Sector& sec, Block blk) {
  const float dt = float(sec.scenario.substep_s);
  const T max_dv(float(sec.scenario.accel_kt_s) * dt), dt_h(dt / 3600.0f), inv_dt(1.0f / dt), half(0.5f), one(1.0f);
  for (int s = 0; s < b.n_slot; ++s) {
    const core::RouteGeom& g = sec.routes[sec.slot_route[s]];
    const int n_leg = int(g.f_s0.size());
    for (int e = blk.e0; e < blk.e1; e += kW<T>) {
      std::size_t i = b.slot_index(s, e);
      auto act = ld<T>(b.active, i) == one;
      if (!any(act)) continue;
      T tas = ld<T>(b.tas, i), along = ld<T>(b.along, i);
      // speed toward the command at no more than the acceleration limit; the trapezoid rule is
      // exact for constant acceleration within the sub-step
      T dv = vmin(vmax(ld<T>(b.tas_cmd, i) - tas, -max_dv), max_dv);
      T along_n = along + (tas + half * dv) * dt_h;
      T tas_n = tas + dv;
      // position on the last leg that starts at or before along_n
      T x = T(g.f_x0[0]) + T(g.f_ux[0]) * (along_n - T(g.f_s0[0]));
      T y = T(g.f_y0[0]) + T(g.f_uy[0]) * (along_n - T(g.f_s0[0]));
      for (int k = 1; k < n_leg; ++k) {
        auto on = along_n >= T(g.f_s0[k]);
        T d = along_n - T(g.f_s0[k]);
        x = select(on, T(g.f_x0[k]) + T(g.f_ux[k]) * d, x);
        y = select(on, T(g.f_y0[k]) + T(g.f_uy[k]) * d, y);
      }
      st<T>(b.along, i, select(act, along_n, along));
      st<T>(b.tas, i, select(act, tas_n, tas));
      st<T>(b.accel, i, select(act, dv * inv_dt, ld<T>(b.accel, i)));
      st<T>(b.x, i, select(act, x, ld<T>(b.x, i)));
      st<T>(b.y, i, select(act, y, ld<T>(b.y, i)));
    }
  }
}

template <class T>
void spawn_exit_t(BatchState& b, const Sector& sec, Block blk) {
  const T one(1.0f);
  // the clock: this sub-step has been flown
  for (int e = blk.e0; e < blk.e1; e += kW<T>) st<T>(b.sub_index, e, ld<T>(b.sub_index, e) + one);
  // exits at the end of the route
  for (int s = 0; s < b.n_slot; ++s) {
    const T len(sec.routes[sec.slot_route[s]].f_length);
    for (int e = blk.e0; e < blk.e1; e += kW<T>) {
      std::size_t i = b.slot_index(s, e);
      auto m = mask_and(ld<T>(b.active, i) == one, ld<T>(b.along, i) >= len);
      if (any(m)) for_set_lanes(m, e, [&](int lane) { core::depart(b, sec, s, lane, false); });
    }
  }
  // spawns that are due
  for (int r = 0; r < b.n_route; ++r) {
    for (int e = blk.e0; e < blk.e1; e += kW<T>) {
      auto m = ld<T>(b.next_spawn_sub, std::size_t(r) * b.n_env_pad + e) <= ld<T>(b.sub_index, e);
      if (any(m)) for_set_lanes(m, e, [&](int lane) { core::spawn_due(b, sec, lane, r); });
    }
  }
}

template <class T>
int near_pairs_t(const BatchState& b, const Sector& sec, Block blk, int32_t* pairs) {
  // each aircraft flies at most tas_max for one decision interval
  const core::Scenario& sc = sec.scenario;
  const double reach = sc.separation_nm + 2.0 * sec.tas_max_kt * sc.decision_interval_s / 3600.0 + 0.01;
  const T reach2(float(reach * reach)), one(1.0f);
  std::array<bool, Sector::kMaxSlots> used;
  slots_in_use<T>(b, blk, used);
  int n = 0;
  for (std::size_t p = 0; p < sec.los_pairs.size(); ++p) {
    auto [i_slot, j_slot] = sec.los_pairs[p];
    if (!used[i_slot] || !used[j_slot]) continue;
    bool near = false;
    for (int e = blk.e0; e < blk.e1 && !near; e += kW<T>) {
      std::size_t i = b.slot_index(i_slot, e), k = b.slot_index(j_slot, e);
      T dx = ld<T>(b.x, i) - ld<T>(b.x, k), dy = ld<T>(b.y, i) - ld<T>(b.y, k);
      near = any(mask_and(mask_and(ld<T>(b.active, i) == one, ld<T>(b.active, k) == one), dx * dx + dy * dy < reach2));
    }
    if (near) pairs[n++] = int32_t(p);
  }
  return n;
}

template <class T>
void separation_t(BatchState& b, const Sector& sec, Block blk, PairList* list) {
  const T sep2(float(sec.scenario.separation_nm * sec.scenario.separation_nm)), one(1.0f);
  std::array<bool, Sector::kMaxSlots> used;
  slots_in_use<T>(b, blk, used);
  if (list) {
    // aircraft that entered during the step were not seen by near_pairs: add all their pairs once
    for (int s = 0; s < b.n_slot; ++s) {
      if (!used[s] || list->slot_added[s]) continue;
      bool fresh = false;
      for (int e = blk.e0; e < blk.e1; e += kW<T>) fresh = fresh || any(ld<T>(b.fresh, b.slot_index(s, e)) == one);
      if (!fresh) continue;
      list->slot_added[s] = 1;
      for (int p : sec.slot_los_pairs[s]) list->pairs[list->n++] = p;
    }
  }
  auto check = [&](int p, int q) {
    for (int e = blk.e0; e < blk.e1; e += kW<T>) {
      std::size_t i = b.slot_index(p, e), k = b.slot_index(q, e);
      T dx = ld<T>(b.x, i) - ld<T>(b.x, k), dy = ld<T>(b.y, i) - ld<T>(b.y, k);
      T d2 = dx * dx + dy * dy;
      // strict < (DAIDALUS): 3.000 nmi is not LOS
      auto m = mask_and(mask_and(ld<T>(b.active, i) == one, ld<T>(b.active, k) == one), d2 < sep2);
      if (any(m)) for_set_lanes(m, e, [&](int lane) { core::on_los(b, sec, p, q, lane); });
    }
  };
  if (list) {
    // a pair listed twice (near, and added for a fresh slot) is checked twice: on_los is idempotent
    for (int k = 0; k < list->n; ++k) {
      auto [p, q] = sec.los_pairs[list->pairs[k]];
      if (used[p] && used[q]) check(p, q);
    }
  } else {
    for (auto [p, q] : sec.los_pairs) {
      if (used[p] && used[q]) check(p, q);
    }
  }
  if (sec.scenario.on_conflict != core::OnConflict::kRemove) return;
  // removals: every pending aircraft leaves; partners still count for each other's closest
  // distance until the whole sub-step's removals are done
  for (int pass = 0; pass < 2; ++pass) {
    for (int s = 0; s < b.n_slot; ++s) {
      if (!used[s]) continue;
      for (int e = blk.e0; e < blk.e1; e += kW<T>) {
        auto m = ld<T>(b.pending_remove, b.slot_index(s, e)) == one;
        if (!any(m)) continue;
        for_set_lanes(m, e, [&](int lane) {
          if (pass == 0) core::depart(b, sec, s, lane, true);
          else b.pending_remove[b.slot_index(s, lane)] = 0.0f;
        });
      }
    }
  }
}

template <class T>
void observe_t(BatchState& b, const Sector& sec, Block blk) {
  const core::Scenario& sc = sec.scenario;
  const std::size_t SP = b.n_lanes();
  const int P = b.n_env_pad;
  const int N = sc.neighbours;
  const T one(1.0f), zero(0.0f), inf(kInf);
  const T inv_len(float(1.0 / sec.max_route_nm));
  const float mid = float(0.5 * (sec.tas_max_kt + sec.tas_min_kt));
  const float inv_half = float(2.0 / (sec.tas_max_kt - sec.tas_min_kt));
  const T inv_amax(float(1.0 / sc.accel_kt_s));
  const T half_sep(float(0.5 * sc.separation_nm / Sector::kSepScaleNm));
  const T sep_feat(float(sc.separation_nm / Sector::kSepScaleNm));
  const T inv_dist(float(1.0 / Sector::kDistScaleNm)), two(2.0f);
  std::array<bool, Sector::kMaxSlots> used;
  slots_in_use<T>(b, blk, used);
  // raw pointers: stores into obs must not make the compiler reload the field pointers
  const float* __restrict px = b.x.data();
  const float* __restrict py = b.y.data();
  const float* __restrict pactive = b.active.data();
  const float* __restrict palong = b.along.data();

  // own features I = (to exit, speed, acceleration, to next conflict point, route, half LOS)
  for (int s = 0; s < b.n_slot; ++s) {
    const core::RouteGeom& g = sec.routes[sec.slot_route[s]];
    for (int e = blk.e0; e < blk.e1; e += kW<T>) {
      std::size_t i = b.slot_index(s, e);
      auto act = ld<T>(b.active, i) == one;
      T along = ld<T>(b.along, i);
      T next = inf;
      for (int k = int(g.f_cp_along.size()) - 1; k >= 0; --k) {
        next = select(along < T(g.f_cp_along[k]), T(g.f_cp_along[k]), next);
      }
      T f[Sector::kOwnFeatures] = {(T(g.f_length) - along) * inv_len,
                                   (ld<T>(b.tas, i) - T(mid)) * T(inv_half),
                                   ld<T>(b.accel, i) * inv_amax,
                                   select(next == inf, one, (next - along) * inv_len),
                                   T(g.f_code),
                                   half_sep};
      for (int k = 0; k < Sector::kOwnFeatures; ++k) {
        T v = select(act, f[k], zero);
        st<T>(b.feat, k * SP + i, v);
        st<T>(b.obs, k * SP + i, v);
      }
    }
  }

  // the N closest allowed aircraft: same route (or merged), or a crossing neither has passed
  for (int o = 0; o < b.n_slot; ++o) {
    const int ro = sec.slot_route[o];
    for (int e = blk.e0; e < blk.e1; e += kW<T>) {
      std::size_t io = b.slot_index(o, e);
      T nd[kMaxNeighbours], nj[kMaxNeighbours];
      for (int k = 0; k < N; ++k) {
        nd[k] = inf;
        nj[k] = T(-1.0f);
      }
      T c2 = inf;
      if (used[o]) {
        T xo = ld<T>(b.x, io), yo = ld<T>(b.y, io), ao = ld<T>(b.along, io);
        for (int j = 0; j < b.n_slot; ++j) {
          if (j == o || !used[j]) continue;
          std::size_t ij = b.slot_index(j, e);
          auto aj = Lanes<T>::load(pactive + ij) == one;
          T dx = xo - Lanes<T>::load(px + ij), dy = yo - Lanes<T>::load(py + ij);
          T d2 = dx * dx + dy * dy;
          c2 = select(mask_and(aj, d2 < c2), d2, c2);
          const core::RoutePairRule& rule = sec.rule(ro, sec.slot_route[j]);
          if (!rule.always && rule.cross_along_own_nm.empty()) continue;
          auto allow = aj;
          if (!rule.always) {
            T other = Lanes<T>::load(palong + ij);
            auto ahead = ao < T(rule.cross_along_own_nm[0]);
            ahead = mask_and(ahead, other < T(rule.cross_along_other_nm[0]));
            for (std::size_t c = 1; c < rule.cross_along_own_nm.size(); ++c) {
              ahead = mask_or(ahead, mask_and(ao < T(rule.cross_along_own_nm[c]),
                                              other < T(rule.cross_along_other_nm[c])));
            }
            allow = mask_and(allow, ahead);
          }
          // insertion into the sorted list; strict < keeps the lower slot first on ties
          T dc = select(allow, d2, inf), jc = T(float(j));
          if (!any(dc < nd[N - 1])) continue;
          for (int k = 0; k < N; ++k) {
            auto closer = dc < nd[k];
            T kd = nd[k], kj = nj[k];
            nd[k] = select(closer, dc, kd);
            nj[k] = select(closer, jc, kj);
            dc = select(closer, kd, dc);
            jc = select(closer, kj, jc);
          }
        }
      }
      // neighbour blocks: (distance, separation minimum, the neighbour's I), zero when missing
      // (and for a free ownship slot, whatever its lane computed)
      auto own_active = ld<T>(b.active, io) == one;
      for (int k = 0; k < N; ++k) {
        auto valid = mask_and(own_active, nd[k] < inf);
        std::size_t base = std::size_t(Sector::kOwnFeatures + Sector::kNeighbourFeatures * k) * SP + io;
        T dfeat = vmin(vsqrt(nd[k]) * inv_dist, two) - one;
        st<T>(b.obs, base, select(valid, dfeat, zero));
        st<T>(b.obs, base + SP, select(valid, sep_feat, zero));
        T slot = select(valid, nj[k], T(-1.0f));
        for (int f = 0; f < Sector::kOwnFeatures; ++f) {
          st<T>(b.obs, base + (2 + f) * SP, gather_slot(b.feat.data() + f * SP, slot, P, e));
        }
        st<T>(b.nb_mask, k * SP + io, select(valid, one, zero));
      }
      // reward of the aircraft that acted and is still here (departures were scored on leaving)
      auto stayed = mask_and(ld<T>(b.acted, io) == one, ld<T>(b.departed, io) == zero);
      T d = vsqrt(sc.closest_over == core::ClosestOver::kAll ? c2 : nd[0]);
      T r = select(d < T(float(sc.reward_los_nm)), -one,
                   select(d < T(float(sc.reward_outer_nm)), -T(float(sc.reward_alpha)) + T(float(sc.reward_beta)) * d,
                          zero));
      st<T>(b.reward, io, select(stayed, r, ld<T>(b.reward, io)));
      st<T>(b.closest, io, select(stayed, vsqrt(c2), ld<T>(b.closest, io)));
    }
  }
}

template <class T>
void run_block(BatchState& b, const Sector& sec, const int32_t* actions, Block blk) {
  // per-thread scratch, sized once
  thread_local std::vector<int32_t> pairs;
  thread_local std::vector<uint8_t> slot_added;
  std::size_t cap = sec.los_pairs.size() * 3;
  if (pairs.size() < cap) pairs.resize(cap);
  if (slot_added.size() < std::size_t(sec.n_slot)) slot_added.resize(sec.n_slot);
  begin_step_t<T>(b, sec, actions, blk);
  PairList list{pairs.data(), slot_added.data(), 0};
  if (sec.prune_pairs) {
    list.n = near_pairs_t<T>(b, sec, blk, list.pairs);
    std::fill(slot_added.begin(), slot_added.end(), 0);
  }
  for (int sub = 0; sub < sec.n_sub; ++sub) {
    kinematics_t<T>(b, sec, blk);
    spawn_exit_t<T>(b, sec, blk);
    separation_t<T>(b, sec, blk, sec.prune_pairs ? &list : nullptr);
  }
  finish_episodes(b, sec, blk);
  observe_t<T>(b, sec, blk);
}

template <class F>
void for_blocks(const BatchState& b, int threads, F&& f) {
  const int n_block = (b.n_env_pad + kBlockEnvs - 1) / kBlockEnvs;
  const int n_threads = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel for schedule(static) num_threads(n_threads)
  for (int k = 0; k < n_block; ++k) {
    f(Block{k * kBlockEnvs, std::min(b.n_env_pad, (k + 1) * kBlockEnvs)});
  }
}

}  // namespace

void begin_step_scalar(BatchState& b, const Sector& sec, const int32_t* a, Block blk) { begin_step_t<float>(b, sec, a, blk); }
void begin_step_simd(BatchState& b, const Sector& sec, const int32_t* a, Block blk) { begin_step_t<VF>(b, sec, a, blk); }
void kinematics_scalar(BatchState& b, const Sector& sec, Block blk) { kinematics_t<float>(b, sec, blk); }
void kinematics_simd(BatchState& b, const Sector& sec, Block blk) { kinematics_t<VF>(b, sec, blk); }
void spawn_exit_scalar(BatchState& b, const Sector& sec, Block blk) { spawn_exit_t<float>(b, sec, blk); }
void spawn_exit_simd(BatchState& b, const Sector& sec, Block blk) { spawn_exit_t<VF>(b, sec, blk); }
int near_pairs_scalar(const BatchState& b, const Sector& sec, Block blk, int32_t* pairs) { return near_pairs_t<float>(b, sec, blk, pairs); }
int near_pairs_simd(const BatchState& b, const Sector& sec, Block blk, int32_t* pairs) { return near_pairs_t<VF>(b, sec, blk, pairs); }
void separation_scalar(BatchState& b, const Sector& sec, Block blk, PairList* l) { separation_t<float>(b, sec, blk, l); }
void separation_simd(BatchState& b, const Sector& sec, Block blk, PairList* l) { separation_t<VF>(b, sec, blk, l); }
void observe_scalar(BatchState& b, const Sector& sec, Block blk) { observe_t<float>(b, sec, blk); }
void observe_simd(BatchState& b, const Sector& sec, Block blk) { observe_t<VF>(b, sec, blk); }

void finish_episodes(BatchState& b, const Sector& sec, Block blk) {
  const int total = sec.scenario.aircraft_per_episode;
  const std::size_t P = b.n_env_pad;
  for (int e = blk.e0; e < std::min(blk.e1, b.n_env); ++e) {
    b.t_end_s[e] = b.time_s(sec, e);
    if (b.next_ac_id[e] < total || b.n_active[e] != 0) continue;
    // all aircraft spawned and gone: report, then reset in place
    b.finished[e] = b.current[e];
    for (int k = 0; k <= b.n_cp; ++k) b.los_cp_finished[k * P + e] = b.los_cp_current[k * P + e];
    b.episode_done[e] = 1;
    b.episode[e]++;
    core::reset_env(b, sec, e);
  }
}

void step(BatchState& b, const Sector& sec, const int32_t* actions, Impl impl, int threads) {
  for_blocks(b, threads, [&](Block blk) {
    if (impl == Impl::kSimd) run_block<VF>(b, sec, actions, blk);
    else run_block<float>(b, sec, actions, blk);
  });
}

void observe_all(BatchState& b, const Sector& sec, Impl impl) {
  for_blocks(b, 0, [&](Block blk) {
    if (impl == Impl::kSimd) observe_t<VF>(b, sec, blk);
    else observe_t<float>(b, sec, blk);
  });
}

}  // namespace airlane::kernels
