// Separation: the pairs that can lose separation within a step (an exact distance bound), the
// loss-of-separation check at every sub-step, and removals.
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

// the near pairs of a block by the neighbour grid: per instance, the pairs of aircraft in the same
// or adjacent cells of a grid whose cells are wider than the reach (so no nearer pair is missed),
// as indices into los_pairs, sorted and without repeats: the list all pairs give
int near_pairs_grid(const BatchState& b, const Sector& sec, Block blk, int32_t* pairs, int32_t* grid_memory,
                    float reach) {
  const int merge = int(std::ceil((double(reach) + 2e-3) / sec.grid_cell_nm));
  CellGrid g = CellGrid::of(sec, merge, grid_memory);
  const float reach2 = reach * reach;
  const std::size_t P = std::size_t(b.n_env_pad), n_los = sec.los_pairs.size();
  const float* px = b.x.data();
  const float* py = b.y.data();
  const float* pactive = b.active.data();
  int n = 0;
  auto compact = [&] {
    std::sort(pairs, pairs + n);
    n = int(std::unique(pairs, pairs + n) - pairs);
  };
  for (int e = blk.e0; e < blk.e1; ++e) {
    g.build(b.n_slot, px + e, py + e, px + e, P, [&](int s) { return pactive[b.slot_index(s, e)] == 1.0f; });
    for (int a = 0; a < g.n_items; ++a) {
      const int i = g.items[a];
      const float xi = g.x(a), yi = g.y(a);
      auto visit = [&](int k) {
        const int j = g.items[k];
        if (j <= i) return;  // each pair once, as (i, j) with i < j like los_pairs
        if (!(dist2_lane(xi, yi, g.x(k), g.y(k)) < reach2)) return;
        const std::vector<int>& of_i = sec.slot_los_pairs[std::size_t(i)];
        auto at = std::lower_bound(of_i.begin(), of_i.end(), std::make_pair(i, j),
                                   [&](int p, std::pair<int, int> ij) { return sec.los_pairs[std::size_t(p)] < ij; });
        if (at != of_i.end() && sec.los_pairs[std::size_t(*at)] == std::make_pair(i, j)) pairs[n++] = *at;
      };
      const int cx = g.col(xi), cy = g.row(yi);
      g.ring(cx, cy, 0, visit);
      g.ring(cx, cy, 1, visit);
    }
    // at most n_los distinct pairs: compacted past that, the next instance's (at most n_los more)
    // still fit the list's 3 x n_los
    if (std::size_t(n) > n_los) compact();
  }
  compact();
  return n;
}

template <class T>
int near_pairs_t(const BatchState& b, const Sector& sec, Block blk, int32_t* pairs, int32_t* grid_memory) {
  // each aircraft flies at most tas_max for one decision interval
  const core::Scenario& sc = sec.scenario;
  // (the safety watch looks further: its pairs must be checked too; wind adds to the ground speed)
  const double wind = sc.uncertainty.wind_max_kt.hi;
  const double reach = std::max(sec.max_separation_nm, sec.watch_nm) +
                       2.0 * (sec.tas_max_kt + wind) * sc.decision_interval_s / 3600.0 + 0.01;
  if (sec.neighbour_grid) return near_pairs_grid(b, sec, blk, pairs, grid_memory, float(reach));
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
      T d2 = dist2_lane(ld<T>(b.x, i), ld<T>(b.y, i), ld<T>(b.x, k), ld<T>(b.y, k));
      near = any(mask_and(mask_and(ld<T>(b.active, i) == one, ld<T>(b.active, k) == one), d2 < reach2));
    }
    if (near) pairs[n++] = int32_t(p);
  }
  return n;
}

template <class T>
void separation_t(BatchState& b, const Sector& sec, Block blk, PairList* list) {
  const T sep2(sec.pair_sep2[0]), one(1.0f);  // one kind: its minimum (the scenario's for its own aircraft)
  // a mixed fleet: each pair's minimum from the table of kinds
  const bool watch = b.n_watch > 0, mixed = b.n_kind_rows > 0;
  const T n_kind(float(sec.n_kind()));
  const T watch2(float(sec.watch_nm * sec.watch_nm));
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
      AIRLANE_ASSERT(list->n + int(sec.slot_los_pairs[s].size()) <= list->capacity);
      for (int p : sec.slot_los_pairs[s]) list->pairs[list->n++] = p;
    }
  }
  auto check = [&](int p, int q) {
    for (int e = blk.e0; e < blk.e1; e += kW<T>) {
      std::size_t i = b.slot_index(p, e), k = b.slot_index(q, e);
      T d2 = dist2_lane(ld<T>(b.x, i), ld<T>(b.y, i), ld<T>(b.x, k), ld<T>(b.y, k));
      // strict < (DAIDALUS): 3.000 nmi is not LOS
      auto both = mask_and(ld<T>(b.active, i) == one, ld<T>(b.active, k) == one);
      T min2 = mixed ? gather_table(sec.pair_sep2.data(), ld<T>(b.kind, i) * n_kind + ld<T>(b.kind, k)) : sep2;
      auto m = mask_and(both, d2 < min2);
      if (any(m)) for_set_lanes(m, e, [&](int lane) { on_los(b, sec, p, q, lane); });
      if (watch) {
        auto w = mask_and(both, d2 < watch2);
        if (any(w)) for_set_lanes(w, e, [&](int lane) { on_close(b, sec, p, q, lane); });
      }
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
          if (pass == 0)
            depart(b, sec, s, lane, true);
          else
            b.pending_remove[b.slot_index(s, lane)] = 0.0f;
        });
      }
    }
  }
}

}  // namespace

int near_pairs_scalar(const BatchState& b, const Sector& sec, Block blk, int32_t* pairs, int32_t* grid) {
  return near_pairs_t<float>(b, sec, blk, pairs, grid);
}
int near_pairs_simd(const BatchState& b, const Sector& sec, Block blk, int32_t* pairs, int32_t* grid) {
  return near_pairs_t<VF>(b, sec, blk, pairs, grid);
}
void separation_scalar(BatchState& b, const Sector& sec, Block blk, PairList* l) {
  separation_t<float>(b, sec, blk, l);
}
void separation_simd(BatchState& b, const Sector& sec, Block blk, PairList* l) { separation_t<VF>(b, sec, blk, l); }
}  // namespace airlane::kernels
