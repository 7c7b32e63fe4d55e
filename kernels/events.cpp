#include "kernels/events.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/atmosphere.hpp"
#include "core/rng.hpp"
#include "kernels/rules.hpp"

namespace airlane::kernels {

using core::BatchState;
using core::Sector;
using core::Stream;

namespace {

// gap to the next arrival of route r after its k-th aircraft [s]
double draw_gap(const BatchState& b, const Sector& sec, int e, int r, int k) {
  const core::Arrival& a = sec.scenario.routes[r].arrival;
  double u =
      core::draw_uniform({b.seed, Stream::kSpawn}, b.key(e), uint32_t(b.episode[e]), (uint64_t(r) << 32) | uint32_t(k));
  if (a.kind == core::ArrivalKind::kChoice) {
    std::size_t i = std::min(a.choices_s.size() - 1, std::size_t(u * double(a.choices_s.size())));
    return a.choices_s[i];
  }
  return -a.mean_s * std::log1p(-u);
}

float initial_tas(const BatchState& b, const Sector& sec, int e, int id) {
  if (!sec.scenario.initial_cas_uniform) return float(sec.tas_init_kt);
  // uniform in CAS; converted once per aircraft in double
  double u = core::draw_uniform({b.seed, Stream::kInitialSpeed}, b.key(e), uint32_t(b.episode[e]), uint64_t(id));
  const core::Scenario& s = sec.scenario;
  double cas = s.initial_cas_lo_kt + u * (s.initial_cas_hi_kt - s.initial_cas_lo_kt);
  return float(core::cas_to_tas_kt(cas, s.flight_level));
}

// the kind of route r's aircraft `id`: the one kind of an unmixed route, else drawn from its mix
int draw_kind(const BatchState& b, const Sector& sec, int e, int r, int id) {
  const auto& cum = sec.route_kinds[std::size_t(r)];
  if (cum.size() == 1) return cum[0].first;
  double u = core::draw_uniform({b.seed, Stream::kType}, b.key(e), uint32_t(b.episode[e]), uint64_t(id));
  for (const auto& [k, upto] : cum)
    if (u < upto) return k;
  return cum.back().first;
}

// the uncertain parts an aircraft keeps for its flight: held report errors, whether it cooperates
// (kFlight blocks of the aircraft id: 0 position, 1 speed, 2 cooperation)
void start_flight(BatchState& b, int s, int e, int id) {
  std::size_t i = b.slot_index(s, e);
  auto block = [&](uint64_t k) {
    return core::draw_bits({b.seed, Stream::kFlight}, b.key(e), uint32_t(b.episode[e]), uint64_t(id) | (k << 32));
  };
  if (b.n_surv) {
    double n0, n1, n2, n3;
    core::normals_from(block(0), n0, n1);
    core::normals_from(block(1), n2, n3);
    b.bias_along[i] = b.lvl_position_sigma_nm[e] * float(n0);
    b.bias_cross[i] = b.lvl_position_sigma_nm[e] * float(n1);
    b.bias_tas[i] = b.lvl_speed_sigma_kt[e] * float(n2);
    b.rep_seen[i] = 0.0f;  // reported from its first observation on
  }
  if (b.n_pilot) {
    b.uncoop[i] = core::uniform_from(block(2)[0]) < double(b.lvl_uncooperative[e]) ? 1.0f : 0.0f;
    b.adv_tas[i] = b.tas_init[i];
    b.adv_due[i] = std::numeric_limits<float>::infinity();
  }
}

// the safety watch: the pairs of slot s are final when it leaves; fold them into the episode's tally
void close_pairs_of(BatchState& b, const Sector& sec, int s, int e) {
  const std::size_t P = b.n_env_pad;
  const float nmac2 = float(sec.nmac_nm * sec.nmac_nm);
  const double bin_nm = sec.watch_nm / core::kWatchBins;
  for (int k = 0; k < b.n_slot; ++k) {
    if (k == s) continue;
    int lo = std::min(s, k), hi = std::max(s, k);
    std::size_t p = (std::size_t(lo) * b.n_slot + hi) * P + e;
    float d2 = b.pair_min_d2[p];
    if (!(d2 < std::numeric_limits<float>::infinity())) continue;
    int bin = std::min(core::kWatchBins - 1, int(std::sqrt(double(d2)) / bin_nm));
    b.watch_hist_cur[std::size_t(bin) * P + e]++;
    if (d2 < nmac2) b.nmac_cur[e]++;
    if (d2 < b.worst_cur_d2[e]) {
      b.worst_cur_d2[e] = d2;
      b.worst_cur_t[e] = b.pair_min_t[p];
      b.worst_cur_a[e] = b.ac_id[b.slot_index(lo, e)];
      b.worst_cur_b[e] = b.ac_id[b.slot_index(hi, e)];
    }
    b.pair_min_d2[p] = std::numeric_limits<float>::infinity();
  }
}

}  // namespace

void set_kind(BatchState& b, const Sector& sec, std::size_t i, int k) {
  const core::Kind& kd = sec.kinds[std::size_t(k)];
  b.kind[i] = float(k);
  b.k_tas_min[i] = float(kd.tas_min_kt);
  b.k_tas_max[i] = float(kd.tas_max_kt);
  b.k_dv[i] = float(kd.accel_kt_s) * float(sec.scenario.substep_s);
  b.k_sep[i] = float(kd.separation_nm);
  b.k_f_lo[i] = kd.f_lo;
  b.k_f_hi[i] = kd.f_hi;
  b.k_f_center[i] = kd.f_center;
  b.k_f_inv[i] = kd.f_inv_scale;
  b.k_f_c0[i] = kd.f_c[0];
  b.k_f_c1[i] = kd.f_c[1];
  b.k_f_c2[i] = kd.f_c[2];
  b.k_f_c3[i] = kd.f_c[3];
  b.k_f_c4[i] = kd.f_c[4];
}

void on_close(BatchState& b, const Sector& sec, int i_slot, int j_slot, int e) {
  std::size_t a = b.slot_index(i_slot, e), c = b.slot_index(j_slot, e);
  float d2 = dist2_lane(b.x[a], b.y[a], b.x[c], b.y[c]);
  std::size_t p = (std::size_t(i_slot) * b.n_slot + j_slot) * b.n_env_pad + e;
  if (d2 < b.pair_min_d2[p]) {
    b.pair_min_d2[p] = d2;
    b.pair_min_t[p] = float(b.time_s(sec, e));
  }
}

void draw_world(BatchState& b, const Sector& sec, int e) {
  if (b.n_unc == 0) return;
  const core::Uncertainty& u = sec.scenario.uncertainty;
  const core::RngKey key{b.seed, Stream::kWorld};
  const uint32_t ep = uint32_t(b.episode[e]);
  core::Philox4x32 w0 = core::draw_bits(key, b.key(e), ep, 0), w1 = core::draw_bits(key, b.key(e), ep, 1);
  auto level = [](const core::Level& l, uint32_t bits) {
    return float(l.lo + (l.hi - l.lo) * core::uniform_from(bits));
  };
  b.lvl_position_sigma_nm[e] = level(u.position_sigma_nm, w0[0]);
  b.lvl_speed_sigma_kt[e] = level(u.speed_sigma_kt, w0[1]);
  b.lvl_dropout[e] = level(u.dropout, w0[2]);
  b.lvl_ignore[e] = level(u.ignore, w0[3]);
  b.lvl_uncooperative[e] = level(u.uncooperative, w1[0]);
  b.lvl_wind_max_kt[e] = level(u.wind_max_kt, w1[1]);
  if (b.n_wind == 0) return;
  // speed uniform in [0, max], the direction it blows toward uniform
  auto wind = [&](uint32_t speed_bits, uint32_t dir_bits, float& wx, float& wy) {
    double v = double(b.lvl_wind_max_kt[e]) * core::uniform_from(speed_bits);
    double th = 6.283185307179586476925286766559 * core::uniform_from(dir_bits);
    wx = float(v * std::cos(th));
    wy = float(v * std::sin(th));
  };
  wind(w1[2], w1[3], b.wind_x[e], b.wind_y[e]);
  b.wind_next_x[e] = b.wind_x[e];
  b.wind_next_y[e] = b.wind_y[e];
  b.wind_change_sub[e] = std::numeric_limits<float>::infinity();
  if (u.wind_change_hi_s >= 0) {
    core::Philox4x32 w2 = core::draw_bits(key, b.key(e), ep, 2);
    double t = u.wind_change_lo_s + (u.wind_change_hi_s - u.wind_change_lo_s) * core::uniform_from(w2[0]);
    b.wind_change_sub[e] = float(std::ceil(t / sec.scenario.substep_s - 1e-9));
    wind(w2[1], w2[2], b.wind_next_x[e], b.wind_next_y[e]);
  }
}

void report_slot(BatchState& b, const Sector& sec, int s, int e) {
  std::size_t i = b.slot_index(s, e);
  if (b.active[i] == 0.0f) {
    b.rep_seen[i] = 0.0f;
    return;
  }
  const core::Uncertainty& u = sec.scenario.uncertainty;
  const float sp = b.lvl_position_sigma_nm[e], sv = b.lvl_speed_sigma_kt[e];
  // this observation's draws: (instance, episode, observation index, slot), blocks 0 position,
  // 1 speed, 2 dropout
  const uint64_t obs_index = uint64_t(b.sub_index[e]) / uint64_t(sec.n_sub);
  const uint64_t idx = core::step_slot_draw(obs_index, s) * 4;
  auto block = [&](uint64_t k) {
    return core::draw_bits({b.seed, Stream::kSurveillance}, b.key(e), uint32_t(b.episode[e]), idx + k);
  };
  float ea = 0, ec = 0, ev = 0;
  if (u.bias) {
    ea = b.bias_along[i];
    ec = b.bias_cross[i];
    ev = b.bias_tas[i];
  } else {
    double n0, n1;
    if (sp > 0.0f) {
      core::normals_from(block(0), n0, n1);
      ea = sp * float(n0);
      ec = sp * float(n1);
    }
    if (sv > 0.0f) {
      core::normals_from(block(1), n0, n1);
      ev = sv * float(n0);
    }
  }
  const float drop = b.lvl_dropout[e];
  b.rep_seen[i] = drop > 0.0f && core::uniform_from(block(2)[0]) < double(drop) ? 0.0f : 1.0f;
  // along-track and cross-track error on the leg flown now: an isotropic 2-D error of sigma per axis
  const core::RouteGeom& g = sec.routes[sec.slot_route[s]];
  int k = leg_index(legs_f(g), b.along[i]);
  float ux = g.f_ux[k], uy = g.f_uy[k];
  b.rep_along[i] = b.along[i] + ea;
  b.rep_x[i] = b.x[i] + (ea * ux - ec * uy);
  b.rep_y[i] = b.y[i] + (ea * uy + ec * ux);
  b.rep_tas[i] = b.tas[i] + ev;
}

void issue_advisory(BatchState& b, const Sector& sec, int s, int e, float target_tas) {
  std::size_t i = b.slot_index(s, e);
  const core::Uncertainty& u = sec.scenario.uncertainty;
  const uint64_t step = uint64_t(b.sub_index[e]) / uint64_t(sec.n_sub);
  core::Philox4x32 r =
      core::draw_bits({b.seed, Stream::kPilot}, b.key(e), uint32_t(b.episode[e]), core::step_slot_draw(step, s));
  if (core::uniform_from(r[0]) < double(b.lvl_ignore[e])) return;  // not followed: nothing changes
  double delay_s = u.response_lo_s + (u.response_hi_s - u.response_lo_s) * core::uniform_from(r[1]);
  b.adv_tas[i] = target_tas;
  b.adv_due[i] = b.sub_index[e] + float(std::ceil(delay_s / sec.scenario.substep_s - 1e-9));
}

float closest_d2(const BatchState& b, const Sector& sec, int s, int e) {
  float best = std::numeric_limits<float>::infinity();
  std::size_t i = b.slot_index(s, e);
  for (int j = 0; j < b.n_slot; ++j) {
    std::size_t k = b.slot_index(j, e);
    if (j == s || (b.active[k] == 0.0f && b.pending_remove[k] == 0.0f)) continue;
    float d2 = dist2_lane(b.x[i], b.y[i], b.x[k], b.y[k]);
    if (sec.scaled) {
      d2 = d2 * (b.n_kind_rows ? sec.pair_scale2[std::size_t(b.kind[i]) * sec.kinds.size() + std::size_t(b.kind[k])]
                               : sec.pair_scale2[0]);
    }
    if (d2 < best) best = d2;
  }
  return best;
}

void spawn_due(BatchState& b, const Sector& sec, int e, int r) {
  std::size_t re = std::size_t(r) * b.n_env_pad + e;
  const core::RouteGeom& g = sec.routes[r];
  const int total = sec.scenario.aircraft_per_episode;
  core::EpisodeMetrics& m = b.current[e];
  while (b.next_spawn_sub[re] <= b.sub_index[e]) {
    if (b.next_ac_id[e] >= total) {
      b.next_spawn_sub[re] = std::numeric_limits<float>::infinity();
      return;
    }
    // lowest free slot of the route
    int s = -1;
    for (int k = g.first_slot; k < g.first_slot + g.n_slot; ++k) {
      if (b.active[b.slot_index(k, e)] == 0.0f) {
        s = k;
        break;
      }
    }
    if (s < 0) {  // cannot happen with the slot bound of build_sector; postpone and count
      m.spawn_delayed++;
      return;
    }
    std::size_t i = b.slot_index(s, e);
    int id = b.next_ac_id[e]++;
    b.active[i] = 1.0f;
    b.fresh[i] = 1.0f;
    b.along[i] = 0.0f;
    const int kind = draw_kind(b, sec, e, r, id);
    const core::Kind& kd = sec.kinds[std::size_t(kind)];
    b.tas[i] = b.tas_cmd[i] = b.tas_init[i] = kd.own ? initial_tas(b, sec, e, id) : float(kd.tas_init_kt);
    if (b.n_kind_rows) set_kind(b, sec, i, kind);
    b.fuel_kg[i] = 0.0f;
    b.n_adv[i] = 0.0f;
    if (b.n_surv || b.n_pilot) start_flight(b, s, e, id);
    b.accel[i] = 0.0f;
    b.x[i] = float(g.x0[0]);
    b.y[i] = float(g.y0[0]);
    b.conflicted[i] = 0.0f;
    b.pending_remove[i] = 0.0f;
    b.t_spawn[i] = float(b.time_s(sec, e));
    b.ac_id[i] = id;
    b.n_active[e]++;
    m.spawned++;
    for (int k = 0; k < b.n_slot; ++k) {
      int lo = std::min(s, k), hi = std::max(s, k);
      b.pair_los[(std::size_t(lo) * b.n_slot + hi) * b.n_env_pad + e] = 0;
    }
    // next arrival of this route: exact time, spawned at the first sub-step at or after it
    int k = b.route_spawned[re]++;
    b.next_spawn_t[re] += draw_gap(b, sec, e, r, k);
    double sub = std::ceil(b.next_spawn_t[re] / sec.scenario.substep_s - 1e-9);
    b.next_spawn_sub[re] = float(sub);
  }
}

void depart(BatchState& b, const Sector& sec, int s, int e, bool removed) {
  std::size_t i = b.slot_index(s, e);
  core::EpisodeMetrics& m = b.current[e];
  if (b.fresh[i] != 0.0f) {
    // entered during this step and never acted: nothing to report for the step
    b.fresh[i] = 0.0f;
  } else {
    float d = std::sqrt(closest_d2(b, sec, s, e));
    b.departed[i] = 1.0f;
    b.closest[i] = d;
    float r = removed ? -1.0f : reward_lane(sec.scenario, d);
    if (sec.scenario.reward_accumulates()) r += b.reward[i];  // the cost terms so far this step
    b.reward[i] = r;
    b.dep_along[i] = b.along[i];
    b.dep_x[i] = b.x[i];
    b.dep_y[i] = b.y[i];
    b.dep_tas[i] = b.tas[i];
    b.dep_conflicted[i] = b.conflicted[i];
    b.dep_ac_id[i] = b.ac_id[i];
  }
  if (b.n_watch) {
    close_pairs_of(b, sec, s, e);
    b.flight_s_cur[e] += b.time_s(sec, e) - double(b.t_spawn[i]);
  }
  // what the flight cost: fuel (types with a model), advisories, and its time against the nominal
  const int kind = b.n_kind_rows ? int(b.kind[i]) : 0;
  if (sec.kinds[std::size_t(kind)].fuel_known) {
    m.fuel_kg_sum += double(b.fuel_kg[i]);
    m.fuel_n++;
  }
  m.advisories += int32_t(b.n_adv[i]);
  m.left++;
  float delay = std::numeric_limits<float>::quiet_NaN();
  if (removed) {
    m.removed++;
  } else {
    m.exited++;
    if (b.conflicted[i] == 0.0f) m.goals++;
    double flight_s = b.time_s(sec, e) - double(b.t_spawn[i]);
    double nominal_s = sec.routes[sec.slot_route[s]].length_nm / double(b.tas_init[i]) * 3600.0;
    m.delay_sum_s += flight_s - nominal_s;
    m.delay_n++;
    m.early_sum_s += std::max(0.0, nominal_s - flight_s);
    m.late_sum_s += std::max(0.0, flight_s - nominal_s);
    delay = float(flight_s - nominal_s);
  }
  b.dep_fuel[i] = b.fuel_kg[i];
  b.dep_adv[i] = b.n_adv[i];
  b.dep_delay[i] = delay;
  b.active[i] = 0.0f;
  if (b.n_surv) b.rep_seen[i] = 0.0f;  // no report of a free slot (whichever slots its block scans)
  b.n_active[e]--;
}

void on_los(BatchState& b, const Sector& sec, int i_slot, int j_slot, int e) {
  core::EpisodeMetrics& m = b.current[e];
  for (int s : {i_slot, j_slot}) {
    std::size_t i = b.slot_index(s, e);
    if (b.conflicted[i] == 0.0f) {
      b.conflicted[i] = 1.0f;
      m.conflicted++;
    }
    if (b.fresh[i] == 0.0f) b.los_step[i] = 1.0f;
    if (sec.scenario.on_conflict == core::OnConflict::kRemove) b.pending_remove[i] = 1.0f;
  }
  uint8_t& seen = b.pair_los[(std::size_t(i_slot) * b.n_slot + j_slot) * b.n_env_pad + e];
  if (!seen) {
    seen = 1;
    m.los_pairs++;
    std::size_t a = b.slot_index(i_slot, e), c = b.slot_index(j_slot, e);
    int bucket = sec.los_bucket(sec.slot_route[i_slot], sec.slot_route[j_slot], 0.5 * (b.x[a] + b.x[c]),
                                0.5 * (b.y[a] + b.y[c]));
    b.los_cp_current[std::size_t(bucket) * b.n_env_pad + e]++;
    if (!b.los_log.empty()) {
      auto uncoop = [&](std::size_t k) { return b.n_pilot > 0 && b.uncoop[k] != 0.0f; };
      auto leg = [&](int slot, std::size_t k) {  // the last leg that starts at or before its place
        const std::vector<float>& s0 = sec.routes[sec.slot_route[slot]].f_s0;
        return int32_t(std::upper_bound(s0.begin() + 1, s0.end(), b.along[k]) - s0.begin()) - 1;
      };
      b.los_log[std::size_t(e)].push_back({b.episode[e], b.ac_id[a], b.ac_id[c], sec.slot_route[i_slot],
                                           sec.slot_route[j_slot], uncoop(a), uncoop(c), leg(i_slot, a),
                                           leg(j_slot, c)});
    }
  }
}

void init_batch(BatchState& b, const Sector& sec, int n_env, uint64_t seed, int first_env) {
  core::allocate_batch(b, sec, n_env, seed, first_env);
  for (int e = 0; e < n_env; ++e) reset_env(b, sec, e);
}

void reset_env(BatchState& b, const Sector& sec, int e) {
  const std::size_t P = b.n_env_pad;
  b.sub_index[e] = 0.0f;
  b.n_active[e] = 0;
  b.next_ac_id[e] = 0;
  b.current[e] = core::EpisodeMetrics{};
  for (int k = 0; k <= b.n_cp; ++k) b.los_cp_current[k * P + e] = 0;
  for (int s = 0; s < b.n_slot; ++s) {
    std::size_t i = b.slot_index(s, e);
    b.active[i] = b.conflicted[i] = b.pending_remove[i] = 0.0f;
  }
  for (std::size_t p = 0; p < std::size_t(b.n_slot) * b.n_slot; ++p) b.pair_los[p * P + e] = 0;
  draw_world(b, sec, e);
  if (b.n_watch) {
    for (int k = 0; k < core::kWatchBins; ++k) b.watch_hist_cur[k * P + e] = 0;
    b.nmac_cur[e] = 0;
    b.flight_s_cur[e] = 0;
    b.worst_cur_d2[e] = std::numeric_limits<float>::infinity();
    b.worst_cur_t[e] = 0;
    b.worst_cur_a[e] = b.worst_cur_b[e] = -1;
  }
  // every route spawns its first aircraft at t = 0; routes are served in index order when the
  // episode's total runs out
  for (int r = 0; r < b.n_route; ++r) {
    b.next_spawn_sub[r * P + e] = 0.0f;
    b.next_spawn_t[r * P + e] = 0.0;
    b.route_spawned[r * P + e] = 0;
  }
  for (int r = 0; r < b.n_route; ++r) spawn_due(b, sec, e, r);
}

}  // namespace airlane::kernels
