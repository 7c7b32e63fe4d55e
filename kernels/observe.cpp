// Observation (paper 3.1): own features, the N closest allowed neighbours, the packed
// observation and its mask; it also leaves each aircraft's closest distances for the reward stage.
#include <algorithm>
#include <cmath>

#include "kernels/block.hpp"
#include "kernels/events.hpp"
#include "kernels/grid.hpp"
#include "kernels/rules.hpp"

namespace airlane::kernels {

namespace {

using core::BatchState;
using core::Sector;

// a neighbour list being filled, sorted by squared distance: slots (-1 none), and with the timing
// observation each one's time to the shared point and who is first there
template <class T>
struct List {
  T d[kMaxNeighbours], j[kMaxNeighbours], t[kMaxNeighbours], g[kMaxNeighbours];
  void clear(int n) {
    for (int k = 0; k < n; ++k) {
      d[k] = T(kInf);
      j[k] = T(-1.0f);
      t[k] = g[k] = T(0.0f);
    }
  }
};
// what the ownship knows of itself for the rules: its place along its route, its speed (>= 1 kt)
template <class T>
struct Own {
  T along, tas;
};

struct Candidates {
  int n;
  bool timing;
  // slot j as a candidate for the list: its seen flag, place along its route and speed as observed,
  // d2 its squared distance as observed. All pairs visit slots in order, so strict < keeps the
  // lower slot first on ties; the grid visits them in any order and breaks ties by slot (by_slot):
  // the same list either way
  template <class T>
  void consider(List<T>& L, const Own<T>& own, const core::RoutePairRule& rule, int j, T seen, T other,
                const float* other_tas, T d2, bool by_slot) const {
    const T one(1.0f), zero(0.0f), inf(kInf);
    const int N = n;
    auto allow = seen == one;
    if (!rule.always) {
      auto ahead = mask_and(own.along < T(rule.cross_along_own_nm[0]), other < T(rule.cross_along_other_nm[0]));
      for (std::size_t c = 1; c < rule.cross_along_own_nm.size(); ++c) {
        ahead = mask_or(ahead,
                        mask_and(own.along < T(rule.cross_along_own_nm[c]), other < T(rule.cross_along_other_nm[c])));
      }
      allow = mask_and(allow, ahead);
    }
    T dc = select(allow, d2, inf), jc = T(float(j));
    auto beats = [&](int k) {
      auto closer = dc < L.d[k];
      return by_slot ? mask_or(closer, mask_and(dc == L.d[k], jc < L.j[k])) : closer;
    };
    if (!any(beats(N - 1))) return;
    T tc = zero, gc = zero;
    if (timing) {
      // the point both reach: the first crossing neither has passed, or on a shared path
      // (same route, or after the merge) the merge point or the leading aircraft's place
      T own_left = zero, other_left = zero;
      if (rule.always) {
        T po = own.along - T(rule.shared_from_own_nm), pj = other - T(rule.shared_from_other_nm);
        T meet = vmax(vmax(po, pj), zero);
        own_left = meet - po;
        other_left = meet - pj;
      } else {
        for (int c = int(rule.cross_along_own_nm.size()) - 1; c >= 0; --c) {
          auto before = mask_and(own.along < T(rule.cross_along_own_nm[c]), other < T(rule.cross_along_other_nm[c]));
          own_left = select(before, T(rule.cross_along_own_nm[c]) - own.along, own_left);
          other_left = select(before, T(rule.cross_along_other_nm[c]) - other, other_left);
        }
      }
      const T s_per_h(3600.0f), two(2.0f);
      T t_own = own_left / own.tas * s_per_h;
      T t_other = other_left / vmax(Lanes<T>::load(other_tas), one) * s_per_h;
      tc = vmin(t_own * T(float(1.0 / Sector::kTimeScaleS)), two) - one;
      gc = vmax(vmin((t_own - t_other) * T(float(1.0 / Sector::kGapScaleS)), one), -one);
    }
    // the list is sorted: no lane goes in above the first place some lane beats, so the
    // places before it are left as they are (the same result as walking them, far fewer selects)
    int k0 = N - 1;
    while (k0 > 0 && any(beats(k0 - 1))) --k0;
    for (int k = k0; k < N; ++k) {
      auto closer = beats(k);
      T kd = L.d[k], kj = L.j[k];
      L.d[k] = select(closer, dc, kd);
      L.j[k] = select(closer, jc, kj);
      dc = select(closer, kd, dc);
      jc = select(closer, kj, jc);
      if (timing) {
        T kt = L.t[k], kg = L.g[k];
        L.t[k] = select(closer, tc, kt);
        L.g[k] = select(closer, gc, kg);
        tc = select(closer, kt, tc);
        gc = select(closer, kg, gc);
      }
    }
  }
};

template <class T>
void observe_t(BatchState& b, const Sector& sec, Block blk, int32_t* grid_memory, bool in_step) {
  const core::Scenario& sc = sec.scenario;
  const std::size_t SP = b.n_lanes();
  const int P = b.n_env_pad;
  const int N = sc.neighbours;
  const T one(1.0f), zero(0.0f), inf(kInf);
  const T inv_len(float(1.0 / sec.max_route_nm));
  const float mid = float(0.5 * (sec.tas_max_kt + sec.tas_min_kt));
  const float inv_half = float(2.0 / (sec.tas_max_kt - sec.tas_min_kt));
  const T inv_amax(float(1.0 / sec.accel_scale_kt_s));
  const T half_sep(float(0.5 * sec.kinds[0].separation_nm / sec.sep_scale_nm));
  const T sep_feat(sec.pair_sep_feat[0]);
  const T inv_dist(float(1.0 / sec.dist_scale_nm)), two(2.0f);
  // a mixed fleet: the half-LOS feature is the own type's, a neighbour's LOS feature the pair's
  // minimum (the paper's design for non-uniform minima), the closest distance in units of each
  // pair's minimum
  const bool mixed = b.n_kind_rows > 0, scaled = sec.scaled;
  // a true squared distance in units where the pair's minimum is separation_nm (a mixed fleet), of
  // an ownship of kind ko and an aircraft of kind kj; lanes or one lane
  auto scaled_d2 = [&](auto d2t, auto ko, auto kj) {
    using V = decltype(d2t);
    if (!scaled) return d2t;
    return d2t *
           (mixed ? gather_table(sec.pair_scale2.data(), ko * V(float(sec.n_kind())) + kj) : V(sec.pair_scale2[0]));
  };
  const float min_scale2 = scaled ? *std::min_element(sec.pair_scale2.begin(), sec.pair_scale2.end()) : 1.0f;
  const T half_per_nm(float(0.5 / sec.sep_scale_nm)), n_kind(float(sec.n_kind()));

  const bool timing = sc.observation == core::Observation::kTiming;
  const bool envelope = sec.n_own > Sector::kOwnFeatures;
  const T min_tas(1.0f);
  std::array<bool, Sector::kMaxSlots> used;
  slots_in_use<T>(b, blk, used);
  // surveillance: other aircraft are seen as reported (rep_*), the ownship as it is unless
  // uncertainty.own; the closest distance for the reward stays true
  const bool surv = b.n_surv > 0, own_rep = surv && sc.uncertainty.own;
  if (surv) {
    for (int s = 0; s < b.n_slot; ++s) {
      if (!used[s]) continue;
      for (int e = blk.e0; e < blk.e1; ++e) report_slot(b, sec, s, e);
    }
  }
  // raw pointers: stores into obs must not make the compiler reload the field pointers
  const float* __restrict px = b.x.data();
  const float* __restrict py = b.y.data();
  const float* __restrict pactive = b.active.data();
  // what an observer sees of another aircraft
  const float* __restrict qx = surv ? b.rep_x.data() : px;
  const float* __restrict qy = surv ? b.rep_y.data() : py;
  const float* __restrict qseen = surv ? b.rep_seen.data() : pactive;
  const float* __restrict palong = surv ? b.rep_along.data() : b.along.data();
  const float* __restrict ptas = surv ? b.rep_tas.data() : b.tas.data();
  // what the ownship knows of itself
  const core::AlignedVec<float>& own_along = own_rep ? b.rep_along : b.along;
  const core::AlignedVec<float>& own_tas = own_rep ? b.rep_tas : b.tas;
  const core::AlignedVec<float>& own_x = own_rep ? b.rep_x : b.x;
  const core::AlignedVec<float>& own_y = own_rep ? b.rep_y : b.y;

  // own features I = (to exit, speed, acceleration, to next conflict point, route, half LOS)
  for (int s = 0; s < b.n_slot; ++s) {
    const core::RouteGeom& g = sec.routes[sec.slot_route[s]];
    for (int e = blk.e0; e < blk.e1; e += kW<T>) {
      std::size_t i = b.slot_index(s, e);
      auto act = ld<T>(b.active, i) == one;
      // (a lane group with no aircraft now nor at the last observation: its rows are zeros already)
      if (in_step && !any(act) && !any(ld<T>(b.acted, i) == one)) continue;
      // the features of (along, tas): the ownship's own row, and the row others gather of it
      auto features = [&](T along, T tas, T* f) {
        T next = inf;
        for (int k = int(g.f_cp_along.size()) - 1; k >= 0; --k) {
          next = select(along < T(g.f_cp_along[k]), T(g.f_cp_along[k]), next);
        }
        f[Sector::kToExit] = (T(g.f_length) - along) * inv_len;
        f[Sector::kSpeed] = (tas - T(mid)) * T(inv_half);
        f[Sector::kAccel] = ld<T>(b.accel, i) * inv_amax;
        f[Sector::kToConflict] = select(next == inf, one, (next - along) * inv_len);
        f[Sector::kRouteCode] = T(g.f_code);
        f[Sector::kHalfLos] = mixed ? ld<T>(b.k_sep, i) * half_per_nm : half_sep;
      };
      T f[Sector::kOwnFeatures], q[Sector::kOwnFeatures];
      features(ld<T>(own_along, i), ld<T>(own_tas, i), f);
      if (surv) features(Lanes<T>::load(palong + i), Lanes<T>::load(ptas + i), q);
      for (int k = 0; k < Sector::kOwnFeatures; ++k) {
        st_stream(b.obs, k * SP + i, select(act, f[k], zero));
        st<T>(b.feat, k * SP + i, select(act, surv ? q[k] : f[k], zero));
      }
      if (envelope) {  // the type's cruise envelope (one type: the sector's, so -1 and 1)
        T lo = mixed ? ld<T>(b.k_tas_min, i) : T(float(sec.tas_min_kt));
        T hi = mixed ? ld<T>(b.k_tas_max, i) : T(float(sec.tas_max_kt));
        st_stream(b.obs, Sector::kEnvMin * SP + i, select(act, (lo - T(mid)) * T(inv_half), zero));
        st_stream(b.obs, Sector::kEnvMax * SP + i, select(act, (hi - T(mid)) * T(inv_half), zero));
      }
    }
  }

  // the N closest allowed aircraft: same route (or merged), or a crossing neither has passed; by
  // all pairs of slots, or with the neighbour grid by a ring search per instance, lane by lane
  const bool grid = sec.neighbour_grid;
  const Candidates cand{N, timing};
  const std::size_t gm = sec.grid_memory();
  // the grids of the block's instances: `seen` what observers see (reported positions, seen
  // aircraft), `live` the true positions of every aircraft (the closest distance); without
  // surveillance one grid is both
  std::array<CellGrid, kBlockEnvs> seen_grid, live_grid;
  if (grid) {
    for (int e = blk.e0; e < blk.e1; ++e) {
      const int k = e - blk.e0;
      CellGrid& sg = seen_grid[std::size_t(k)];
      sg = CellGrid::of(sec, 1, grid_memory + std::size_t(2 * k) * gm);
      sg.build(b.n_slot, qx + e, qy + e, palong + e, std::size_t(P),
               [&](int s) { return used[s] && qseen[b.slot_index(s, e)] == 1.0f; });
      live_grid[std::size_t(k)] = sg;
      if (surv) {
        CellGrid& lg = live_grid[std::size_t(k)];
        lg = CellGrid::of(sec, 1, grid_memory + std::size_t(2 * k + 1) * gm);
        lg.build(b.n_slot, px + e, py + e, px + e, std::size_t(P),
                 [&](int s) { return used[s] && pactive[b.slot_index(s, e)] == 1.0f; });
      }
    }
  }
  for (int o = 0; o < b.n_slot; ++o) {
    const int ro = sec.slot_route[o];
    for (int e = blk.e0; e < blk.e1; e += kW<T>) {
      std::size_t io = b.slot_index(o, e);
      List<T> L;
      L.clear(N);
      T c2 = inf;
      auto own_active = ld<T>(b.active, io) == one;
      auto acted = ld<T>(b.acted, io) == one;
      // Within a step, a lane group whose rows are zeros already is left alone: the observation's
      // arrays are the state's largest and most of a block's slots are empty. Its rows hold the
      // last observation, where no lane was active: begin_step copied that activity into `acted`
      // (the arena starts at zero, and nothing between an observation and the next step spawns).
      if (in_step && !any(own_active) && !any(acted)) {
        st<T>(b.closest_nb, io, inf);
        continue;
      }
      auto stayed = mask_and(acted, ld<T>(b.departed, io) == zero);
      if (used[o] && !grid) {
        T xt = ld<T>(b.x, io), yt = ld<T>(b.y, io);  // true, for the closest distance
        T xo = ld<T>(own_x, io), yo = ld<T>(own_y, io);
        const Own<T> own{ld<T>(own_along, io), vmax(ld<T>(own_tas, io), min_tas)};  // free lanes hold 0 kt
        T ko = mixed ? ld<T>(b.kind, io) : zero;
        auto own_live = ld<T>(b.active, io) == one;  // the lanes whose closest distance is kept
        // folds lane group ij into the closest aircraft of any route (for the reward); its true squared distance
        auto closest_on = [&](std::size_t ij) {
          auto aj = Lanes<T>::load(pactive + ij) == one;
          T d2t = dist2_lane(xt, yt, Lanes<T>::load(px + ij), Lanes<T>::load(py + ij));
          T d2c = scaled_d2(d2t, ko, mixed ? ld<T>(b.kind, ij) : zero);
          c2 = select(mask_and(aj, d2c < c2), d2c, c2);
          return d2t;
        };
        for (int j = 0; j < b.n_slot; ++j) {
          if (j == o || !used[j]) continue;
          const core::RoutePairRule& rule = sec.rule(ro, sec.slot_route[j]);
          if (!rule.observes()) continue;
          std::size_t ij = b.slot_index(j, e);
          T d2t = closest_on(ij);
          T d2 = surv ? dist2_lane(xo, yo, Lanes<T>::load(qx + ij), Lanes<T>::load(qy + ij)) : d2t;
          cand.consider(L, own, rule, j, Lanes<T>::load(qseen + ij), Lanes<T>::load(palong + ij), ptas + ij, d2, false);
        }
        // routes whose aircraft are never observed count only for the closest distance: they are
        // visited last, and skipped where no lane's closest can be beaten from their polyline (the
        // minimum of the same values in another order: the same result)
        for (int r = 0; r < sec.n_route(); ++r) {
          const core::RoutePairRule& rule = sec.rule(ro, r);
          if (rule.observes()) continue;
          const float gap = float(rule.min_dist_nm) - 1e-3f;  // float positions lie within 1e-3 nm of it
          if (sec.prune_pairs && gap > 0.0f && !any(mask_and(own_live, c2 > T(gap * gap * min_scale2)))) continue;
          const core::RouteGeom& gr = sec.routes[r];
          for (int j = gr.first_slot; j < gr.first_slot + gr.n_slot; ++j)
            if (j != o && used[j]) closest_on(b.slot_index(j, e));
        }
      } else if (used[o]) {
        // the grid: each lane of the group searched alone (a live ownship's list; where it is
        // kept, the closest distance), then the lanes gathered back into the group's vectors
        alignas(64) float lane_d[kMaxNeighbours][kW<T>], lane_j[kMaxNeighbours][kW<T>];
        alignas(64) float lane_t[kMaxNeighbours][kW<T>], lane_g[kMaxNeighbours][kW<T>], lane_c2[kW<T>];
        for (int l = 0; l < kW<T>; ++l) {
          const std::size_t i = io + std::size_t(l);
          const std::size_t inst = std::size_t(e + l - blk.e0);  // in the block
          List<float> LL;
          LL.clear(N);
          float cc2 = kInf;
          if (pactive[i] == 1.0f) {
            const CellGrid& g = seen_grid[inst];
            const float xo = own_x[i], yo = own_y[i];
            const Own<float> own{own_along[i], std::max(own_tas[i], 1.0f)};
            // (the grid holds only seen aircraft, with their reported places along their routes)
            auto visit = [&](int k) {
              const int j = g.items[k];
              if (j == o) return;
              const core::RoutePairRule& rule = sec.rule(ro, sec.slot_route[j]);
              if (!rule.observes()) return;
              cand.consider(LL, own, rule, j, 1.0f, g.aux(k), ptas + b.slot_index(j, e + l),
                            dist2_lane(xo, yo, g.x(k), g.y(k)), true);
            };
            // ring by ring from the ownship's cell until nothing beyond can enter the list
            const int cx = g.col(xo), cy = g.row(yo);
            for (int r = 0; g.ring(cx, cy, r, visit); ++r) {
              const float bd = g.beyond(r);
              if (LL.d[N - 1] < bd * bd) break;
            }
          }
          if (b.acted[i] == 1.0f && b.departed[i] == 0.0f) {
            // the closest aircraft of any route (a minimum: any order gives it)
            const CellGrid& g = live_grid[inst];
            const float xt = px[i], yt = py[i], ko = mixed ? b.kind[i] : 0.0f;
            auto visit = [&](int k) {
              const int j = g.items[k];
              if (j == o) return;
              const float kj = mixed ? b.kind[b.slot_index(j, e + l)] : 0.0f;
              float d2c = scaled_d2(dist2_lane(xt, yt, g.x(k), g.y(k)), ko, kj);
              if (d2c < cc2) cc2 = d2c;
            };
            const int cx = g.col(xt), cy = g.row(yt);
            for (int r = 0; g.ring(cx, cy, r, visit); ++r) {
              const float bd = g.beyond(r);
              if (cc2 < (bd * bd) * min_scale2) break;
            }
          }
          for (int n = 0; n < N; ++n) {
            lane_d[n][l] = LL.d[n], lane_j[n][l] = LL.j[n];
            lane_t[n][l] = LL.t[n], lane_g[n][l] = LL.g[n];
          }
          lane_c2[l] = cc2;
        }
        for (int n = 0; n < N; ++n) {
          L.d[n] = Lanes<T>::load(lane_d[n]), L.j[n] = Lanes<T>::load(lane_j[n]);
          L.t[n] = Lanes<T>::load(lane_t[n]), L.g[n] = Lanes<T>::load(lane_g[n]);
        }
        c2 = Lanes<T>::load(lane_c2);
      }
      // neighbour blocks: (distance, separation minimum, the neighbour's I), zero when missing
      // (and for a free ownship slot, whatever its lane computed)
      for (int k = 0; k < N; ++k) {
        auto valid = mask_and(own_active, L.d[k] < inf);
        std::size_t base = std::size_t(sec.n_own + Sector::kNeighbourFeatures * k) * SP + io;
        if (!any(valid)) {  // no lane has a k-th neighbour: the block is zeros (no gathers)
          for (int f = 0; f < Sector::kNeighbourFeatures; ++f) st_stream(b.obs, base + f * SP, zero);
          st_stream(b.nb_mask, k * SP + io, zero);
          continue;
        }
        T dfeat = vmin(vsqrt(L.d[k]) * inv_dist, two) - one;
        st_stream(b.obs, base + Sector::kNbDistance * SP, select(valid, dfeat, zero));
        T slot = select(valid, L.j[k], T(-1.0f));
        T sep_k = sep_feat;
        if (mixed) {
          T kj = gather_slot(b.kind.data(), slot, P, e);
          sep_k = gather_table(sec.pair_sep_feat.data(), ld<T>(b.kind, io) * n_kind + kj);
        }
        st_stream(b.obs, base + Sector::kNbSeparation * SP, select(valid, sep_k, zero));
        for (int f = 0; f < Sector::kOwnFeatures; ++f) {
          // (the timing observation writes its own two in place of these: not gathered)
          if (timing && (f == Sector::kToConflict || f == Sector::kHalfLos)) continue;
          st_stream(b.obs, base + (Sector::kNbOwn + f) * SP, gather_slot(b.feat.data() + f * SP, slot, P, e));
        }
        if (timing) {  // in place of the neighbour's distance to its next conflict point and half LOS
          st_stream(b.obs, base + (Sector::kNbOwn + Sector::kToConflict) * SP, select(valid, L.t[k], zero));
          st_stream(b.obs, base + (Sector::kNbOwn + Sector::kHalfLos) * SP, select(valid, L.g[k], zero));
        }
        st_stream(b.nb_mask, k * SP + io, select(valid, one, zero));
      }
      // the closest aircraft (any, and among the filtered neighbours) for the reward stage
      st<T>(b.closest_nb, io, select(own_active, vsqrt(L.d[0]), inf));
      st<T>(b.closest, io, select(stayed, vsqrt(c2), ld<T>(b.closest, io)));
    }
  }
  stream_fence();
}

}  // namespace

void observe_scalar(BatchState& b, const Sector& sec, Block blk, int32_t* grid, bool in_step) {
  observe_t<float>(b, sec, blk, grid, in_step);
}
void observe_simd(BatchState& b, const Sector& sec, Block blk, int32_t* grid, bool in_step) {
  observe_t<VF>(b, sec, blk, grid, in_step);
}
}  // namespace airlane::kernels
