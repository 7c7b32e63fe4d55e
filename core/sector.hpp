// Sector: everything derived once from a Scenario (route geometry, conflict points, the slot
// layout, kernel constants). Immutable while the batch runs (MuJoCo's mjModel to BatchState's mjData).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/scenario.hpp"

namespace airlane::core {

struct RouteGeom {
  // legs: leg k starts at along s0[k] [nm] at (x0[k], y0[k]) with unit direction (ux[k], uy[k])
  std::vector<double> s0, x0, y0, ux, uy;
  double length_nm = 0;
  std::vector<double> cp_along_nm;  // conflict points on this route, ascending along the route
  std::vector<int> cp_id;           // their ids, same order
  int first_slot = 0, n_slot = 0;   // this route's slots are [first_slot, first_slot + n_slot)
  // float copies for the kernels
  std::vector<float> f_s0, f_x0, f_y0, f_ux, f_uy, f_cp_along;
  float f_length = 0;
  float f_code = 0;  // route identifier feature: 2 r / (R - 1) - 1, 0 for a single route
};

struct ConflictPoint {
  int id = 0;
  int route_a = 0, route_b = 0;  // route_a < route_b
  double x_nm = 0, y_nm = 0;
  double along_a_nm = 0, along_b_nm = 0;  // where each route reaches it
  bool merge = false;                     // the routes share their path from here on
  std::string label;                      // "I1", "M1", ...
};

// which aircraft of route b an aircraft of route a may observe (paper 3.1, state space)
struct RoutePairRule {
  bool always = false;  // same route, or routes that merge (after the merge they are one route)
  // always: where the shared path starts on each route (the merge point; 0, 0 for the same route)
  float shared_from_own_nm = 0, shared_from_other_nm = 0;
  // crossings: allowed while ownship along < a_along and intruder along < b_along
  std::vector<float> cross_along_own_nm, cross_along_other_nm;
  bool can_meet = true;    // false: the polylines never come within the separation minimum
  double min_dist_nm = 0;  // the closest the two polylines come (0 for the same route, or crossing)
  // an aircraft of the own route may ever observe one of the other (else it counts only as the closest)
  bool observes() const { return always || !cross_along_own_nm.empty(); }
};

// one kind of aircraft flown in a sector: kind 0 is the scenario's own `aircraft` when a route has no
// mix, the others the types named in the mixes, in order of first mention
struct Kind {
  std::string type;  // the type's name ("B744", ...)
  std::string cls;   // its separation class
  bool own = false;  // the scenario's own aircraft (its initial speed: initial_cas_kt or the range)
  double tas_min_kt = 0, tas_max_kt = 0, tas_init_kt = 0;  // ISA at the flight level
  double accel_kt_s = 0, separation_nm = 0;                // its class's minimum
  bool fuel_known = false;
  // the fuel fit for the kernels: kg/s = c0 + x (c1 + x (c2 + x (c3 + x c4))), x = (clamp(tas, lo, hi) - center) *
  // inv_scale
  float f_lo = 1, f_hi = 1, f_center = 0, f_inv_scale = 1;  // (no model: coefficients 0, flow 0)
  float f_c[5] = {0, 0, 0, 0, 0};
};

struct Sector {
  Scenario scenario;
  std::vector<RouteGeom> routes;
  std::vector<ConflictPoint> conflict_points;
  std::vector<RoutePairRule> pair_rule;          // (n_route x n_route), [own * n_route + other]
  std::vector<int> slot_route;                   // (n_slot): every slot belongs to one route for life
  std::vector<std::pair<int, int>> los_pairs;    // slot pairs i < j whose routes can come within the minimum
  std::vector<std::vector<int>> slot_los_pairs;  // (n_slot): indices into los_pairs that involve the slot
  // skip, for a whole decision step, pairs too far apart to lose separation within it, and in the
  // observation routes too far to hold anyone's closest aircraft (exact: distance bounds); tests
  // turn it off to prove it changes nothing
  bool prune_pairs = true;
  // the safety watch (airlane safety; 0 = off): every pair's closest approach within watch_nm is
  // tracked at every sub-step, pairs closer than nmac_nm counted
  double watch_nm = 0, nmac_nm = 0;
  // the fleet: kinds flown, per route the cumulative probability of each (kind, P(kind <= k));
  // mixed = more than one kind, so that the kernels read per-slot type fields
  std::vector<Kind> kinds;
  std::vector<std::vector<std::pair<int, double>>> route_kinds;
  bool mixed = false;
  bool any_fuel = false;  // some kind has a fuel model
  // per pair of kinds (ka * n_kind + kb): the separation minimum squared [nm^2], and the square of
  // separation_nm / that minimum (distances in units where every pair's minimum is separation_nm:
  // how the reward and `closest` measure a mixed fleet)
  std::vector<float> pair_sep2, pair_scale2;
  std::vector<float> pair_sep_feat;  // the minimum as the observation's LOS feature (/ sep_scale_nm)
  std::vector<double> pair_sep_nm;
  bool scaled = false;           // some pair's minimum is not separation_nm (so distances are rescaled)
  double max_separation_nm = 0;  // the largest pair minimum
  double accel_scale_kt_s = 0;   // the largest acceleration (observation scale)
  // observation scales of distances: kDistScaleNm and kSepScaleNm for the paper's 3 nm, in
  // proportion for other minima (a 0.3 nm low-altitude sector sees 2 nm where case1 sees 20)
  double dist_scale_nm = kDistScaleNm, sep_scale_nm = kSepScaleNm;
  int n_kind() const { return int(kinds.size()); }
  double pair_minimum_nm(int ka, int kb) const { return pair_sep_nm[std::size_t(ka) * kinds.size() + kb]; }
  int n_slot = 0;
  static constexpr int kMaxSlots = 4096;
  // neighbour search by a uniform grid per instance (kernels/grid.hpp) instead of all pairs of
  // slots: the observation's neighbours and closest aircraft, and the pairs near enough to meet.
  // The same results (tests compare it with all pairs); on by default from kGridSlots slots, where
  // all pairs cost more than the grid (docs/results/dense)
  static constexpr int kGridSlots = 1024;
  bool neighbour_grid = false;
  // the grid's geometry: the routes' bounding box, square cells of grid_cell_nm (aircraft outside
  // the box fall into its edge cells)
  double grid_x0_nm = 0, grid_y0_nm = 0, grid_cell_nm = 1;
  int grid_nx = 1, grid_ny = 1;
  // int32s of scratch one grid needs (cell starts, then five per slot)
  std::size_t grid_memory() const { return std::size_t(grid_nx) * std::size_t(grid_ny) + 1 + 5 * std::size_t(n_slot); }
  int n_sub = 12;  // physics sub-steps per decision interval
  double max_route_nm = 0;
  double tas_min_kt = 0, tas_max_kt = 0, tas_init_kt = 0;  // ISA at the flight level
  int n_obs = 0;                                           // observation width: n_own + 8 * neighbours
  int n_own = 0;  // own features: kOwnFeatures, + kEnvelopeFeatures with Scenario::observe_envelope
  static constexpr int kOwnFeatures = 6;
  // own features I, in order: to exit, speed, acceleration, to the next conflict point, route code, half LOS
  static constexpr int kToExit = 0, kSpeed = 1, kAccel = 2, kToConflict = 3, kRouteCode = 4, kHalfLos = 5;
  // then, with observe_envelope, the type's minimum and maximum cruise TAS on kSpeed's scale (the
  // ownship's only: a neighbour block holds the kOwnFeatures)
  static constexpr int kEnvelopeFeatures = 2, kEnvMin = 6, kEnvMax = 7;
  // a neighbour block: distance, the pair's separation, then the neighbour's own features I
  static constexpr int kNeighbourFeatures = 8;
  static constexpr int kNbDistance = 0, kNbSeparation = 1, kNbOwn = 2;
  static constexpr int kMaxNeighbours = 16;  // N observed (scenario "neighbours", at most)
  // observation scales (README, "Observation")
  static constexpr double kDistScaleNm = 20;  // neighbour distance: min(d / 20, 2) - 1
  static constexpr double kSepScaleNm = 10;   // separation features: value / 10 nm
  // observation "timing": time to the shared point min(t / 300 s, 2) - 1; who is first there
  // clamp((t_own - t_neighbour) / 120 s, -1, 1)
  static constexpr double kTimeScaleS = 300, kGapScaleS = 120;

  int n_route() const { return int(routes.size()); }
  const RoutePairRule& rule(int own, int other) const { return pair_rule[own * n_route() + other]; }
  // the conflict-point bucket of a LOS pair (index into conflict_points, or n_cp for "along route")
  int los_bucket(int route_a, int route_b, double x_nm, double y_nm) const;
};

// the index of a draw made per (decision step, slot) (core/rng.hpp's policy, surveillance and pilot
// streams): step * 1024 + slot below slot 1024, the layout from when sectors had at most 1024 slots
// (so their draws stay as they were), and a region of its own for the slots beyond
inline uint64_t step_slot_draw(uint64_t step, int slot) {
  constexpr uint64_t kOld = 1024;
  if (uint64_t(slot) < kOld) return step * kOld + uint64_t(slot);
  return (uint64_t(1) << 56) + step * uint64_t(Sector::kMaxSlots) + uint64_t(slot);
}

// derives geometry and the slot layout; throws InputError on geometry it cannot model.
// slot_headwind_kt: the slots also hold a route's aircraft flown at minimum cruise into that much
// headwind (the resolution ceiling's slowest run, kernels/ceiling.hpp); the flights are the same,
// only the slot layout differs
Sector build_sector(const Scenario& s, double slot_headwind_kt = 0.0);

}  // namespace airlane::core
