// Observation (paper 3.1): own features, the N closest allowed neighbours, the packed
// observation and its mask; it also leaves each aircraft's closest distances for the reward stage.
#include <algorithm>
#include <cmath>

#include "kernels/block.hpp"
#include "kernels/events.hpp"
#include "kernels/rules.hpp"

namespace airlane::kernels {

namespace {

using core::BatchState;
using core::Sector;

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
  const T inv_amax(float(1.0 / sec.accel_scale_kt_s));
  const T half_sep(float(0.5 * sec.kinds[0].separation_nm / sec.sep_scale_nm));
  const T sep_feat(sec.pair_sep_feat[0]);
  const T inv_dist(float(1.0 / sec.dist_scale_nm)), two(2.0f);
  // a mixed fleet: the half-LOS feature is the own type's, a neighbour's LOS feature the pair's
  // minimum (the paper's design for non-uniform minima), the closest distance in units of each
  // pair's minimum
  const bool mixed = b.n_kind_rows > 0, scaled = sec.scaled;
  const T scale0(sec.pair_scale2[0]);
  const float min_scale2 = scaled ? *std::min_element(sec.pair_scale2.begin(), sec.pair_scale2.end()) : 1.0f;
  const T half_per_nm(float(0.5 / sec.sep_scale_nm)), n_kind(float(sec.n_kind()));

  const bool timing = sc.observation == core::Observation::kTiming;
  const T inv_time(float(1.0 / Sector::kTimeScaleS)), inv_gap(float(1.0 / Sector::kGapScaleS));
  const T s_per_h(3600.0f), min_tas(1.0f);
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
        st<T>(b.obs, k * SP + i, select(act, f[k], zero));
        st<T>(b.feat, k * SP + i, select(act, surv ? q[k] : f[k], zero));
      }
    }
  }

  // the N closest allowed aircraft: same route (or merged), or a crossing neither has passed
  for (int o = 0; o < b.n_slot; ++o) {
    const int ro = sec.slot_route[o];
    for (int e = blk.e0; e < blk.e1; e += kW<T>) {
      std::size_t io = b.slot_index(o, e);
      T nd[kMaxNeighbours], nj[kMaxNeighbours];
      T nt[kMaxNeighbours], ng[kMaxNeighbours];  // timing: own time to the shared point, who is first
      for (int k = 0; k < N; ++k) {
        nd[k] = inf;
        nj[k] = T(-1.0f);
        nt[k] = ng[k] = zero;
      }
      T c2 = inf;
      if (used[o]) {
        T xt = ld<T>(b.x, io), yt = ld<T>(b.y, io);  // true, for the closest distance
        T xo = ld<T>(own_x, io), yo = ld<T>(own_y, io), ao = ld<T>(own_along, io);
        T vo = vmax(ld<T>(own_tas, io), min_tas);  // free lanes hold 0 kt
        T ko = mixed ? ld<T>(b.kind, io) : zero;
        auto own_live = ld<T>(b.active, io) == one;  // the lanes whose closest distance is kept
        // folds lane group ij into the closest aircraft of any route (for the reward); its true squared distance
        auto closest_on = [&](std::size_t ij) {
          auto aj = Lanes<T>::load(pactive + ij) == one;
          T d2t = dist2_lane(xt, yt, Lanes<T>::load(px + ij), Lanes<T>::load(py + ij));
          T d2c = d2t;
          if (scaled)
            d2c = d2t * (mixed ? gather_table(sec.pair_scale2.data(), ko * n_kind + ld<T>(b.kind, ij)) : scale0);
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
          auto allow = Lanes<T>::load(qseen + ij) == one;
          if (!rule.always) {
            T other = Lanes<T>::load(palong + ij);
            auto ahead = ao < T(rule.cross_along_own_nm[0]);
            ahead = mask_and(ahead, other < T(rule.cross_along_other_nm[0]));
            for (std::size_t c = 1; c < rule.cross_along_own_nm.size(); ++c) {
              ahead =
                  mask_or(ahead, mask_and(ao < T(rule.cross_along_own_nm[c]), other < T(rule.cross_along_other_nm[c])));
            }
            allow = mask_and(allow, ahead);
          }
          // insertion into the sorted list; strict < keeps the lower slot first on ties
          T dc = select(allow, d2, inf), jc = T(float(j));
          if (!any(dc < nd[N - 1])) continue;
          T tc = zero, gc = zero;
          if (timing) {
            // the point both reach: the first crossing neither has passed, or on a shared path
            // (same route, or after the merge) the merge point or the leading aircraft's place
            T other = Lanes<T>::load(palong + ij), own_left = zero, other_left = zero;
            if (rule.always) {
              T po = ao - T(rule.shared_from_own_nm), pj = other - T(rule.shared_from_other_nm);
              T meet = vmax(vmax(po, pj), zero);
              own_left = meet - po;
              other_left = meet - pj;
            } else {
              for (int c = int(rule.cross_along_own_nm.size()) - 1; c >= 0; --c) {
                auto before = mask_and(ao < T(rule.cross_along_own_nm[c]), other < T(rule.cross_along_other_nm[c]));
                own_left = select(before, T(rule.cross_along_own_nm[c]) - ao, own_left);
                other_left = select(before, T(rule.cross_along_other_nm[c]) - other, other_left);
              }
            }
            T t_own = own_left / vo * s_per_h;
            T t_other = other_left / vmax(Lanes<T>::load(ptas + ij), min_tas) * s_per_h;
            tc = vmin(t_own * inv_time, two) - one;
            gc = vmax(vmin((t_own - t_other) * inv_gap, one), -one);
          }
          // the list is sorted: no lane goes in above the first place some lane beats, so the
          // places before it are left as they are (the same result as walking them, far fewer selects)
          int k0 = N - 1;
          while (k0 > 0 && any(dc < nd[k0 - 1])) --k0;
          for (int k = k0; k < N; ++k) {
            auto closer = dc < nd[k];
            T kd = nd[k], kj = nj[k];
            nd[k] = select(closer, dc, kd);
            nj[k] = select(closer, jc, kj);
            dc = select(closer, kd, dc);
            jc = select(closer, kj, jc);
            if (timing) {
              T kt = nt[k], kg = ng[k];
              nt[k] = select(closer, tc, kt);
              ng[k] = select(closer, gc, kg);
              tc = select(closer, kt, tc);
              gc = select(closer, kg, gc);
            }
          }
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
      }
      // neighbour blocks: (distance, separation minimum, the neighbour's I), zero when missing
      // (and for a free ownship slot, whatever its lane computed)
      auto own_active = ld<T>(b.active, io) == one;
      for (int k = 0; k < N; ++k) {
        auto valid = mask_and(own_active, nd[k] < inf);
        std::size_t base = std::size_t(Sector::kOwnFeatures + Sector::kNeighbourFeatures * k) * SP + io;
        T dfeat = vmin(vsqrt(nd[k]) * inv_dist, two) - one;
        st<T>(b.obs, base + Sector::kNbDistance * SP, select(valid, dfeat, zero));
        T slot = select(valid, nj[k], T(-1.0f));
        T sep_k = sep_feat;
        if (mixed) {
          T kj = gather_slot(b.kind.data(), slot, P, e);
          sep_k = gather_table(sec.pair_sep_feat.data(), ld<T>(b.kind, io) * n_kind + kj);
        }
        st<T>(b.obs, base + Sector::kNbSeparation * SP, select(valid, sep_k, zero));
        for (int f = 0; f < Sector::kOwnFeatures; ++f) {
          st<T>(b.obs, base + (Sector::kNbOwn + f) * SP, gather_slot(b.feat.data() + f * SP, slot, P, e));
        }
        if (timing) {  // in place of the neighbour's distance to its next conflict point and half LOS
          st<T>(b.obs, base + (Sector::kNbOwn + Sector::kToConflict) * SP, select(valid, nt[k], zero));
          st<T>(b.obs, base + (Sector::kNbOwn + Sector::kHalfLos) * SP, select(valid, ng[k], zero));
        }
        st<T>(b.nb_mask, k * SP + io, select(valid, one, zero));
      }
      // the closest aircraft (any, and among the filtered neighbours) for the reward stage
      st<T>(b.closest_nb, io, select(own_active, vsqrt(nd[0]), inf));
      auto stayed = mask_and(ld<T>(b.acted, io) == one, ld<T>(b.departed, io) == zero);
      st<T>(b.closest, io, select(stayed, vsqrt(c2), ld<T>(b.closest, io)));
    }
  }
}

}  // namespace

void observe_scalar(BatchState& b, const Sector& sec, Block blk) { observe_t<float>(b, sec, blk); }
void observe_simd(BatchState& b, const Sector& sec, Block blk) { observe_t<VF>(b, sec, blk); }
}  // namespace airlane::kernels
