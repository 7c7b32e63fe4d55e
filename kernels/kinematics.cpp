// Kinematics: the action sets the commanded speed; each sub-step flies toward it at the
// acceleration limit and along the route.
#include <cmath>

#include "kernels/block.hpp"
#include "kernels/events.hpp"
#include "kernels/rules.hpp"

namespace airlane::kernels {

namespace {

using core::BatchState;
using core::Sector;

inline float load_action(const int32_t* a, float) { return float(*a); }
#ifndef AIRLANE_NO_SIMD
inline VF load_action(const int32_t* a, VF) { return xsimd::batch_cast<float>(VI::load_unaligned(a)); }
#endif

template <class T>
void begin_step_t(BatchState& b, const Sector& sec, const int32_t* actions, Block blk) {
  const T tmin(float(sec.tas_min_kt)), tmax(float(sec.tas_max_kt)), zero(0.0f), one(1.0f), two(2.0f);
  const T adv_tol(kAdvisoryToleranceKt), adv_w(float(sec.scenario.reward_per_advisory));
  const bool pilots = b.n_pilot > 0, mixed = b.n_kind_rows > 0, adv_cost = sec.scenario.reward_per_advisory != 0;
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
      // (a mixed fleet: each its own type's envelope)
      T lo = mixed ? ld<T>(b.k_tas_min, i) : tmin, hi = mixed ? ld<T>(b.k_tas_max, i) : tmax;
      T cmd = select(a == zero, lo, select(a == two, hi, tas));
      // an advisory is a change of the command (against the one pending, else the one flown) by
      // more than the tolerance; counted for the flight, and charged when reward.per_advisory is set
      T last = pilots ? select(ld<T>(b.adv_due, i) < T(kInf), ld<T>(b.adv_tas, i), ld<T>(b.tas_cmd, i))
                      : ld<T>(b.tas_cmd, i);
      auto changed = mask_and(act == one, mask_or(cmd - last > adv_tol, last - cmd > adv_tol));
      st<T>(b.n_adv, i, select(changed, ld<T>(b.n_adv, i) + one, ld<T>(b.n_adv, i)));
      if (adv_cost) st<T>(b.reward, i, select(changed, zero - adv_w, zero));
      if (!pilots) {
        st<T>(b.tas_cmd, i, select(act == one, cmd, ld<T>(b.tas_cmd, i)));
        continue;
      }
      // an uncooperative pilot receives none that matter
      auto issued = mask_and(mask_and(act == one, ld<T>(b.uncoop, i) == zero), cmd != last);
      if (any(issued)) {
        alignas(64) float cmds[16];
        Lanes<T>::store(cmds, cmd);
        for_set_lanes(issued, e, [&](int lane) { issue_advisory(b, sec, s, lane, cmds[lane - e]); });
      }
    }
  }
  for (int e = blk.e0; e < blk.e1; ++e) b.episode_done[e] = 0;
}

template <class T>
void kinematics_t(BatchState& b, const Sector& sec, Block blk) {
  const float dt = float(sec.scenario.substep_s);
  const float delay_w = float(sec.scenario.reward_delay_per_s);
  const T max_dv(float(sec.scenario.accel_kt_s) * dt), dt_h(dt / 3600.0f), inv_dt(1.0f / dt), half(0.5f), one(1.0f),
      zero(0.0f), t_dt(dt);
  const bool pilots = b.n_pilot > 0, wind = b.n_wind > 0, mixed = b.n_kind_rows > 0;
  // fuel: the kind's fit at the mean TAS of the sub-step (a one-kind sector: its constants)
  const core::Kind& k0 = sec.kinds[0];
  const bool fuel = sec.any_fuel;
  const float fuel_w = float(sec.scenario.reward_fuel_per_kg);
  const float excess_w = float(sec.scenario.reward_fuel_excess_per_kg);
  if (wind) {  // the episode's one change of wind, when it is due
    for (int e = blk.e0; e < blk.e1; e += kW<T>) {
      auto now = ld<T>(b.wind_change_sub, e) <= ld<T>(b.sub_index, e);
      st<T>(b.wind_x, e, select(now, ld<T>(b.wind_next_x, e), ld<T>(b.wind_x, e)));
      st<T>(b.wind_y, e, select(now, ld<T>(b.wind_next_y, e), ld<T>(b.wind_y, e)));
      st<T>(b.wind_change_sub, e, select(now, T(kInf), ld<T>(b.wind_change_sub, e)));
    }
  }
  for (int s = 0; s < b.n_slot; ++s) {
    const LegTable<float> legs = legs_f(sec.routes[sec.slot_route[s]]);
    for (int e = blk.e0; e < blk.e1; e += kW<T>) {
      std::size_t i = b.slot_index(s, e);
      auto act = ld<T>(b.active, i) == one;
      if (!any(act)) continue;
      T tas = ld<T>(b.tas, i), along = ld<T>(b.along, i);
      if (pilots) {  // an advisory whose delay has run out is flown from this sub-step on
        T due = ld<T>(b.adv_due, i);
        auto now = mask_and(act, due <= ld<T>(b.sub_index, e));
        st<T>(b.tas_cmd, i, select(now, ld<T>(b.adv_tas, i), ld<T>(b.tas_cmd, i)));
        st<T>(b.adv_due, i, select(now, T(kInf), due));
      }
      // speed toward the command at no more than the acceleration limit; the trapezoid rule is
      // exact for constant acceleration within the sub-step
      T dv_lim = mixed ? ld<T>(b.k_dv, i) : max_dv;
      T dv = vmin(vmax(ld<T>(b.tas_cmd, i) - tas, -dv_lim), dv_lim);
      T air = tas + half * dv;  // mean TAS over the sub-step
      // the lanes a reward term charges: an aircraft that acted (not one that entered the slot during
      // the step, nor one that already left: its reward is final)
      auto acting = [&] {
        return mask_and(mask_and(act, ld<T>(b.acted, i) == one),
                        mask_and(ld<T>(b.departed, i) == zero, ld<T>(b.fresh, i) == zero));
      };
      // the kind's fuel flow [kg/s] at TAS v
      auto flow = [&](T v) {
        T flo = mixed ? ld<T>(b.k_f_lo, i) : T(k0.f_lo), fhi = mixed ? ld<T>(b.k_f_hi, i) : T(k0.f_hi);
        T fc = mixed ? ld<T>(b.k_f_center, i) : T(k0.f_center), fs = mixed ? ld<T>(b.k_f_inv, i) : T(k0.f_inv_scale);
        T x = (vmin(vmax(v, flo), fhi) - fc) * fs;
        // outside the table: the drag law of that side, flow ~ v^2 above it, ~ 1 / v^2 below it
        // (one division: r = (max(v, hi) / hi) (lo / min(v, lo)), 1 inside the table)
        T r = (vmax(v, fhi) * flo) / (fhi * vmin(v, flo));
        T ff = mixed ? ld<T>(b.k_f_c4, i) : T(k0.f_c[4]);
        ff = ff * x + (mixed ? ld<T>(b.k_f_c3, i) : T(k0.f_c[3]));
        ff = ff * x + (mixed ? ld<T>(b.k_f_c2, i) : T(k0.f_c[2]));
        ff = ff * x + (mixed ? ld<T>(b.k_f_c1, i) : T(k0.f_c[1]));
        ff = ff * x + (mixed ? ld<T>(b.k_f_c0, i) : T(k0.f_c[0]));
        return ff * (r * r);
      };
      T kg = zero;
      if (fuel) {
        kg = flow(air) * t_dt;
        st<T>(b.fuel_kg, i, select(act, ld<T>(b.fuel_kg, i) + kg, ld<T>(b.fuel_kg, i)));
        if (fuel_w != 0.0f) {
          st<T>(b.reward, i, select(acting(), ld<T>(b.reward, i) - T(fuel_w) * kg, ld<T>(b.reward, i)));
        }
      }
      if (wind) {  // ground speed = TAS + the wind's component along the leg flown now
        T ux, uy;
        direction_lane(legs, along, ux, uy);
        air = air + (ld<T>(b.wind_x, e) * ux + ld<T>(b.wind_y, e) * uy);
      }
      T along_n = along + air * dt_h;
      T tas_n = tas + dv;
      // position on the last leg that starts at or before along_n
      T x, y;
      position_lane(legs, along_n, x, y);
      st<T>(b.along, i, select(act, along_n, along));
      st<T>(b.tas, i, select(act, tas_n, tas));
      st<T>(b.accel, i, select(act, dv * inv_dt, ld<T>(b.accel, i)));
      st<T>(b.x, i, select(act, x, ld<T>(b.x, i)));
      st<T>(b.y, i, select(act, y, ld<T>(b.y, i)));
      if (fuel && excess_w != 0.0f) {
        // the fuel beyond the nominal cruise's over the distance flown (kg per nm there: flow x 3600 / TAS)
        T nominal = vmax(ld<T>(b.tas_init, i), one);
        T excess = kg - flow(nominal) * T(3600.0f) / nominal * (along_n - along);
        st<T>(b.reward, i, select(acting(), ld<T>(b.reward, i) - T(excess_w) * excess, ld<T>(b.reward, i)));
      }
      if (delay_w != 0.0f) {
        // the delay this sub-step adds
        T late = T(dt) - (along_n - along) * T(3600.0f) / ld<T>(b.tas_init, i);
        st<T>(b.reward, i, select(acting(), ld<T>(b.reward, i) - T(delay_w) * late, ld<T>(b.reward, i)));
      }
    }
  }
}

}  // namespace

void begin_step_scalar(BatchState& b, const Sector& sec, const int32_t* a, Block blk) {
  begin_step_t<float>(b, sec, a, blk);
}
void begin_step_simd(BatchState& b, const Sector& sec, const int32_t* a, Block blk) {
  begin_step_t<VF>(b, sec, a, blk);
}
void kinematics_scalar(BatchState& b, const Sector& sec, Block blk) { kinematics_t<float>(b, sec, blk); }
void kinematics_simd(BatchState& b, const Sector& sec, Block blk) { kinematics_t<VF>(b, sec, blk); }
}  // namespace airlane::kernels
