// Spawn and exit: the clock, departures at the route's end, due arrivals, and the end of an
// episode with the in-place reset.
#include <cmath>

#include "kernels/block.hpp"
#include "kernels/events.hpp"
#include "kernels/rules.hpp"

namespace airlane::kernels {

namespace {

using core::BatchState;
using core::Sector;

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
      if (any(m)) for_set_lanes(m, e, [&](int lane) { depart(b, sec, s, lane, false); });
    }
  }
  // spawns that are due
  for (int r = 0; r < b.n_route; ++r) {
    for (int e = blk.e0; e < blk.e1; e += kW<T>) {
      auto m = ld<T>(b.next_spawn_sub, std::size_t(r) * b.n_env_pad + e) <= ld<T>(b.sub_index, e);
      if (any(m)) for_set_lanes(m, e, [&](int lane) { spawn_due(b, sec, lane, r); });
    }
  }
}

}  // namespace

void spawn_exit_scalar(BatchState& b, const Sector& sec, Block blk) { spawn_exit_t<float>(b, sec, blk); }
void spawn_exit_simd(BatchState& b, const Sector& sec, Block blk) { spawn_exit_t<VF>(b, sec, blk); }

void finish_episodes(BatchState& b, const Sector& sec, Block blk) {
  const int total = sec.scenario.aircraft_per_episode;
  const std::size_t P = b.n_env_pad;
  for (int e = blk.e0; e < std::min(blk.e1, b.n_env); ++e) {
    b.t_end_s[e] = b.time_s(sec, e);
    if (b.next_ac_id[e] < total || b.n_active[e] != 0) continue;
    // all aircraft spawned and gone: report, then reset in place
    b.finished[e] = b.current[e];
    for (int k = 0; k <= b.n_cp; ++k) b.los_cp_finished[k * P + e] = b.los_cp_current[k * P + e];
    if (b.n_watch) {
      for (int k = 0; k < core::kWatchBins; ++k) b.watch_hist_fin[k * P + e] = b.watch_hist_cur[k * P + e];
      b.nmac_fin[e] = b.nmac_cur[e];
      b.flight_s_fin[e] = b.flight_s_cur[e];
      b.worst_fin_d2[e] = b.worst_cur_d2[e];
      b.worst_fin_t[e] = b.worst_cur_t[e];
      b.worst_fin_a[e] = b.worst_cur_a[e];
      b.worst_fin_b[e] = b.worst_cur_b[e];
    }
    b.episode_done[e] = 1;
    b.episode[e]++;
    reset_env(b, sec, e);
  }
}

}  // namespace airlane::kernels
