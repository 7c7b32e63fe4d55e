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
  int64_t pairs_one = 0;   // of one uncooperative aircraft and one that no speed profile saves (straight routes)
  int64_t aircraft = 0;    // aircraft in at least one unavoidable pair
  // per episode, ordered by (env, episode) as run_episodes orders them: its unavoidable pairs
  // (lower id first, ascending)
  std::vector<std::vector<std::pair<int32_t, int32_t>>> pairs;
  double resolution() const { return flights > 0 ? 1.0 - double(aircraft) / double(flights) : 1.0; }
};

// The episodes of `opt` in `world` (a scenario with its uncertainty) flown twice with ideal pilots
// (no response delay, no ignored advisory; the uncooperative aircraft, the wind, the arrivals and
// the initial speeds as drawn in `world`): every cooperative aircraft at maximum cruise throughout,
// then at minimum cruise throughout. Unavoidable, so lost by every controller:
// - a pair of two uncooperative aircraft that loses separation (their flights never change);
// - a pair of an uncooperative aircraft and a cooperative one, both on straight routes (one leg),
//   that loses separation in both runs: on straight routes the pair's loss-of-separation region in
//   (time, distance flown) is connected, and every speed profile the cooperative one can fly runs
//   between its two extremes, so it meets the region too.
// Throws core::InputError for a scenario whose conflicts remove aircraft (on_conflict "remove").
Ceiling resolution_ceiling(const core::Scenario& world, RunOptions opt);

}  // namespace airlane::kernels
