// The rules of a step, each written once as a lane template: T = float is one lane (the scalar
// reference and the rare-event handlers), T = VF a SIMD batch of instances, T = double the
// geometry helpers outside the step. The reward is reward_lane plus, when the scenario sets reward.delay_per_s, the
// delay term kinematics adds.
#pragma once
#include "core/sector.hpp"
#include "kernels/simd.hpp"

namespace airlane::kernels {

// a change of the commanded speed by more than this is an advisory [kt] (a "hold" that keeps the
// speed flown differs from the command by rounding only)
inline constexpr float kAdvisoryToleranceKt = 0.5f;

// the paper's reward for the distance d [nm] to the closest aircraft: -1 in LOS, -alpha + beta d
// inside the outer ring, 0 beyond
template <class T>
inline T reward_lane(const core::Scenario& s, T d) {
  const T one(1.0f), zero(0.0f);
  T ring = -T(float(s.reward_alpha)) + T(float(s.reward_beta)) * d;
  return select(d < T(float(s.reward_los_nm)), -one, select(d < T(float(s.reward_outer_nm)), ring, zero));
}

// squared distance between two positions
template <class T>
inline T dist2_lane(T xa, T ya, T xb, T yb) {
  T dx = xa - xb, dy = ya - yb;
  return dx * dx + dy * dy;
}

// leg tables of a route in the precision S of the caller (the kernels fly float, helpers double)
template <class S>
struct LegTable {
  const S *s0, *x0, *y0, *ux, *uy;
  int n;
};
inline LegTable<float> legs_f(const core::RouteGeom& g) {
  return {g.f_s0.data(), g.f_x0.data(), g.f_y0.data(), g.f_ux.data(), g.f_uy.data(), int(g.f_s0.size())};
}
inline LegTable<double> legs_d(const core::RouteGeom& g) {
  return {g.s0.data(), g.x0.data(), g.y0.data(), g.ux.data(), g.uy.data(), int(g.s0.size())};
}

// position at `along` on the last leg that starts at or before it (before the first leg: the first
// leg extended backwards)
template <class T, class S>
inline void position_lane(const LegTable<S>& L, T along, T& x, T& y) {
  x = T(L.x0[0]) + T(L.ux[0]) * (along - T(L.s0[0]));
  y = T(L.y0[0]) + T(L.uy[0]) * (along - T(L.s0[0]));
  for (int k = 1; k < L.n; ++k) {
    auto on = along >= T(L.s0[k]);
    T d = along - T(L.s0[k]);
    x = select(on, T(L.x0[k]) + T(L.ux[k]) * d, x);
    y = select(on, T(L.y0[k]) + T(L.uy[k]) * d, y);
  }
}

// unit direction of the last leg that starts at or before `along` (the first leg before it)
template <class T, class S>
inline void direction_lane(const LegTable<S>& L, T along, T& ux, T& uy) {
  ux = T(L.ux[0]);
  uy = T(L.uy[0]);
  for (int k = 1; k < L.n; ++k) {
    auto on = along >= T(L.s0[k]);
    ux = select(on, T(L.ux[k]), ux);
    uy = select(on, T(L.uy[k]), uy);
  }
}

// index of the last leg that starts at or before `along` (one lane)
template <class S>
inline int leg_index(const LegTable<S>& L, S along) {
  int k = 0;
  for (int i = 1; i < L.n; ++i) {
    if (along >= L.s0[i]) k = i;
  }
  return k;
}

// position on route r in double (tests, the viewer, controllers)
inline core::Point position(const core::Sector& sec, int r, double along_nm) {
  double x, y;
  position_lane(legs_d(sec.routes[r]), along_nm, x, y);
  return {x, y};
}

}  // namespace airlane::kernels
