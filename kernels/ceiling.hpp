// The resolution ceiling: loss-of-separation pairs that no speed-advisory controller can avoid, so
// an upper bound on the resolution rate of any controller (docs/model.md, "`airlane ceiling`").
#pragma once
#include <cstdint>
#include <utility>
#include <vector>

#include "core/scenario.hpp"
#include "kernels/runner.hpp"

namespace airlane::kernels {

struct Ceiling {
  int64_t episodes = 0, flights = 0;
  int64_t pairs_both = 0;  // unavoidable LOS pairs of two uncooperative aircraft
  int64_t pairs_one = 0;   // of one uncooperative aircraft and one that no speed profile saves
  int64_t pairs_coop = 0;  // of two cooperative aircraft that no pair of speed profiles saves
  int64_t aircraft = 0;    // aircraft in at least one unavoidable pair
  // per episode, ordered by (env, episode) as run_episodes orders them: its unavoidable pairs
  // (lower id first, ascending)
  std::vector<std::vector<std::pair<int32_t, int32_t>>> pairs;
  double resolution() const { return flights > 0 ? 1.0 - double(aircraft) / double(flights) : 1.0; }
};

// The episodes of `opt` in `world` (a scenario with its uncertainty) flown with ideal pilots (no
// response delay, no ignored advisory; the uncooperative aircraft, the wind, the arrivals and the
// initial speeds as drawn in `world`), every cooperative aircraft at one extreme throughout: all at
// maximum cruise, all at minimum cruise, and for each bit k of the aircraft ids those with bit k
// set at maximum and the others at minimum, and the reverse. No aircraft's flight depends on
// another's there, so these runs hold, for every pair, both aircraft at each pair of extremes.
// Unavoidable, so lost by every controller:
// - a pair of two uncooperative aircraft that loses separation (their flights never change);
// - a pair of an uncooperative aircraft and a cooperative one that loses separation with the
//   cooperative one at maximum and at minimum cruise, both times entering it on the same legs;
// - a pair of two cooperative aircraft that loses separation with one at maximum and the other at
//   minimum cruise, and the other way round, both times entering it on the same legs.
// Why: on one leg each, the places (along own, along other) within the minimum form a convex set;
// every profile flown lies between the extremes, and a profile that missed the set would leave it
// wholly on one side, where one of the extremes would miss it too (docs/model.md).
// Throws core::InputError for a scenario whose conflicts remove aircraft (on_conflict "remove").
Ceiling resolution_ceiling(const core::Scenario& world, RunOptions opt);

}  // namespace airlane::kernels
