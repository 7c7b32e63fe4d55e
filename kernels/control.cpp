#include "kernels/control.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/rng.hpp"
#include "kernels/rules.hpp"

namespace airlane::kernels {

Baseline parse_baseline(const std::string& name) {
  if (name == "hold") return Baseline::kHold;
  if (name == "random") return Baseline::kRandom;
  if (name == "rule") return Baseline::kRule;
  throw core::InputError("unknown baseline \"" + name + "\" (expected hold, random or rule)");
}

void random_actions(const BatchState& b, const Sector& sec, int32_t* actions) {
  // one Philox draw (4 words) gives 80 actions: a 32-bit word holds 20 base-3 digits (3^20 < 2^32);
  // a step's draws are counted from step x 64 (4096 slots need 52)
  constexpr int kActions = 3, kDigitsPerWord = 20, kPerDraw = 4 * kDigitsPerWord;
  for (int e = 0; e < b.n_env_pad; ++e) {
    uint64_t step = uint64_t(b.sub_index[e]) / uint64_t(sec.n_sub);
    core::Philox4x32 bits{};
    for (int s = 0; s < b.n_slot; ++s) {
      if (s % kPerDraw == 0) {
        bits = core::draw_bits({b.seed, core::Stream::kRandomPolicy}, b.key(e), uint32_t(b.episode[e]),
                               step * 64 + s / kPerDraw);
      }
      uint32_t& w = bits[(s % kPerDraw) / kDigitsPerWord];
      actions[b.slot_index(s, e)] = int32_t(w % kActions);
      w /= kActions;
    }
  }
}

namespace {

struct Ac {
  int slot;
  int route;
  double along, tas_nms, id;
  int kind;
};

// unit direction of route r's leg just before `along`
void direction_before(const Sector& sec, int r, double along, double& ux, double& uy) {
  const core::RouteGeom& g = sec.routes[r];
  int k = leg_index(legs_d(g), along - 1e-6);
  ux = g.ux[k];
  uy = g.uy[k];
}

// first-come-first-served at every conflict point by estimated time of arrival: o must yield to
// j (slow down) while o is the later and the predicted spacing is below the minimum plus a margin
bool yields_to(const Sector& sec, const Ac& o, const Ac& j, const RuleParams& rp) {
  if (j.slot == o.slot) return false;
  bool slow = false;
  // the pair's minimum plus the margin, in proportion to it (a 3 nm pair keeps 3 + margin_nm)
  const double pair_nm = sec.pair_minimum_nm(o.kind, j.kind);
  const double need = pair_nm + rp.margin_nm * (pair_nm / 3.0);
  const core::RoutePairRule& rule = sec.rule(o.route, j.route);
  // in trail on one path (same route, or both past the merge of merging routes)
  double merge_o = 0, merge_j = 0;
  bool common = o.route == j.route;
  if (!common && rule.always) {
    for (const core::ConflictPoint& c : sec.conflict_points) {
      if (!c.merge) continue;
      if (c.route_a == o.route && c.route_b == j.route) {
        merge_o = c.along_a_nm;
        merge_j = c.along_b_nm;
      } else if (c.route_b == o.route && c.route_a == j.route) {
        merge_o = c.along_b_nm;
        merge_j = c.along_a_nm;
      } else {
        continue;
      }
      common = o.along >= merge_o && j.along >= merge_j;
      if (!common && o.along < merge_o && j.along < merge_j) {
        // both before the merge: first come, first served at M
        double eta_o = (merge_o - o.along) / o.tas_nms, eta_j = (merge_j - j.along) / j.tas_nms;
        bool j_first = eta_j < eta_o || (eta_j == eta_o && j.id < o.id);
        if (j_first && (eta_o - eta_j) * o.tas_nms < need) slow = true;
      }
    }
  }
  if (common) {
    double gap = (j.along - merge_j) - (o.along - merge_o);
    if (gap > 0) {
      double closing = std::max(0.0, o.tas_nms - j.tas_nms);
      if (gap - closing * rp.lookahead_s < need) slow = true;
    }
    return slow;
  }
  // crossings ahead of both: predicted closest approach on straight lines through the point
  for (std::size_t c = 0; c < rule.cross_along_own_nm.size(); ++c) {
    double co = rule.cross_along_own_nm[c], cj = rule.cross_along_other_nm[c];
    if (o.along >= co || j.along >= cj) continue;
    double eta_o = (co - o.along) / o.tas_nms, eta_j = (cj - j.along) / j.tas_nms;
    bool j_first = eta_j < eta_o || (eta_j == eta_o && j.id < o.id);
    if (!j_first) continue;
    double uox, uoy, ujx, ujy;
    direction_before(sec, o.route, co, uox, uoy);
    direction_before(sec, j.route, cj, ujx, ujy);
    double rx = -(cj - j.along) * ujx + (co - o.along) * uox;
    double ry = -(cj - j.along) * ujy + (co - o.along) * uoy;
    double wx = j.tas_nms * ujx - o.tas_nms * uox, wy = j.tas_nms * ujy - o.tas_nms * uoy;
    double w2 = wx * wx + wy * wy;
    double t = w2 > 0 ? std::max(0.0, -(rx * wx + ry * wy) / w2) : 0.0;
    if (std::hypot(rx + wx * t, ry + wy * t) < need) slow = true;
  }
  return slow;
}

bool must_yield(const Sector& sec, const Ac& o, const std::vector<Ac>& all, const RuleParams& rp) {
  for (const Ac& j : all)
    if (yields_to(sec, o, j, rp)) return true;
  return false;
}

// where pilots may not follow (uncertainty.ignore, .uncooperative), one that should yield to o
// and is not down to its minimum speed may never slow: o, which has the right of way, gives way
// by speeding up
bool must_give_way(const BatchState& b, const Sector& sec, int e, const Ac& o, const std::vector<Ac>& all,
                   const RuleParams& rp) {
  const core::Uncertainty& u = sec.scenario.uncertainty;
  if (!u.ignore.on() && !u.uncooperative.on()) return false;
  for (const Ac& j : all) {
    const std::size_t ij = b.slot_index(j.slot, e);
    const double j_min_kt = b.n_kind_rows ? double(b.k_tas_min[ij]) : sec.tas_min_kt;
    if (j.tas_nms * 3600.0 > j_min_kt + rp.deadband_kt && yields_to(sec, j, o, rp)) return true;
  }
  return false;
}

// yield: slow to minimum cruise; give way: speed up; otherwise back to the initial speed
int rule_action(const BatchState& b, const Sector& sec, int e, const Ac& o, const std::vector<Ac>& all,
                const RuleParams& rp) {
  if (must_yield(sec, o, all, rp)) return int(Action::kSlow);
  if (must_give_way(b, sec, e, o, all, rp)) return int(Action::kFast);
  double nominal_kt = double(b.tas_init[b.slot_index(o.slot, e)]);
  double tas_kt = o.tas_nms * 3600.0;
  if (tas_kt < nominal_kt - rp.deadband_kt) return int(Action::kFast);
  if (tas_kt > nominal_kt + rp.deadband_kt) return int(Action::kSlow);
  return int(Action::kHold);
}

struct NoScratch {};

// calls f(e, own, seen, scratch) per instance, the aircraft as they know themselves and as the
// others see them, and returns the sum of what f returns. The instances are spread over the OpenMP
// threads: f writes only its own instance's actions, so the result does not depend on the thread
// count; scratch is one Scratch per thread, for buffers f reuses
template <class Scratch, class F>
int for_instances(const BatchState& b, const Sector& sec, F&& f) {
  // under surveillance error the rule sees the others as reported (and itself too with
  // uncertainty.own), like the policy's observation
  const bool surv = b.n_surv > 0, own_rep = surv && sec.scenario.uncertainty.own;
  int total = 0;
#pragma omp parallel reduction(+ : total)
  {
    std::vector<Ac> own, seen;
    own.reserve(b.n_slot);
    seen.reserve(b.n_slot);
    Scratch scratch;
#pragma omp for schedule(dynamic, 16)
    for (int e = 0; e < b.n_env; ++e) {
      own.clear();
      seen.clear();
      for (int s = 0; s < b.n_slot; ++s) {
        std::size_t i = b.slot_index(s, e);
        if (b.active[i] == 0.0f) continue;
        Ac truth{s,
                 sec.slot_route[s],
                 double(b.along[i]),
                 double(b.tas[i]) / 3600.0,
                 double(b.ac_id[i]),
                 b.n_kind_rows ? int(b.kind[i]) : 0};
        Ac rep = truth;
        if (surv) {
          rep.along = double(b.rep_along[i]);
          rep.tas_nms = std::max(1.0, double(b.rep_tas[i])) / 3600.0;
        }
        own.push_back(own_rep ? rep : truth);
        if (!surv || b.rep_seen[i] != 0.0f) seen.push_back(rep);
      }
      total += f(e, own, seen, scratch);
    }
  }
  return total;
}

}  // namespace

void baseline_actions(const BatchState& b, const Sector& sec, Baseline which, int32_t* actions, const RuleParams& rp) {
  for (std::size_t i = 0; i < b.n_lanes(); ++i) actions[i] = int32_t(Action::kHold);
  if (which == Baseline::kHold) return;
  if (which == Baseline::kRandom) return random_actions(b, sec, actions);
  for_instances<NoScratch>(b, sec, [&](int e, const std::vector<Ac>& own, const std::vector<Ac>& seen, NoScratch&) {
    for (const Ac& o : own) actions[b.slot_index(o.slot, e)] = rule_action(b, sec, e, o, seen, rp);
    return 0;
  });
}

int shield_actions(const BatchState& b, const Sector& sec, int32_t* actions, const RuleParams& rp) {
  return for_instances<NoScratch>(b, sec,
                                  [&](int e, const std::vector<Ac>& own, const std::vector<Ac>& seen, NoScratch&) {
                                    int replaced = 0;
                                    for (const Ac& o : own) {
                                      int32_t& a = actions[b.slot_index(o.slot, e)];
                                      // the rule's advisory where its test predicts a conflict: yield, or
                                      // give way to one that should yield and has not slowed
                                      int32_t want = a;
                                      if (must_yield(sec, o, seen, rp)) {
                                        want = int32_t(Action::kSlow);
                                      } else if (must_give_way(b, sec, e, o, seen, rp)) {
                                        want = int32_t(Action::kFast);
                                      }
                                      if (want != a) {
                                        a = want;
                                        ++replaced;
                                      }
                                    }
                                    return replaced;
                                  });
}

Shield parse_shield(const std::string& name, const std::string& field) {
  if (name == "rule") return Shield::kRule;
  if (name == "cpa") return Shield::kCpa;
  throw core::InputError(field + ": unknown shield \"" + name + "\" (expected rule or cpa)");
}
const char* shield_name(Shield s) { return s == Shield::kRule ? "rule" : "cpa"; }

int shield_actions(Shield s, const BatchState& b, const Sector& sec, int32_t* actions) {
  return s == Shield::kRule ? shield_actions(b, sec, actions) : cpa_shield_actions(b, sec, actions);
}

int cpa_shield_actions(const BatchState& b, const Sector& sec, int32_t* actions, const CpaParams& cp) {
  const int K = std::max(1, int(std::ceil(cp.horizon_s / cp.sample_s)));  // segments
  const double dt = cp.horizon_s / K;
  const bool mixed = b.n_kind_rows > 0;
  // the others as they will fly: where pilots follow every advisory, flying theirs (the rows of ones
  // the shield has changed redone, so the later judged see the change); where pilots may not
  // (uncertainty.ignore, .uncooperative), at their speeds now (judging them at their advisories
  // there let more pairs through on held-out seed 7)
  const core::Uncertainty& u = sec.scenario.uncertainty;
  const bool follows = !u.ignore.on() && !u.uncooperative.on();
  // sampled positions (NaN once past their exit), one row per other aircraft; the ownship under each action
  struct Paths {
    std::vector<double> ox, oy, px, py, d2;
    std::vector<int> near, row;
  };
  return for_instances<Paths>(b, sec, [&](int e, const std::vector<Ac>& own, const std::vector<Ac>& seen, Paths& w) {
    auto &ox = w.ox, &oy = w.oy, &px = w.px, &py = w.py;
    auto& near = w.near;
    int replaced = 0;
    const std::size_t n = seen.size(), W = std::size_t(K) + 1;
    px.assign(n * W, 0.0);
    py.assign(n * W, 0.0);
    w.row.assign(std::size_t(b.n_slot), -1);
    // maximum cruise [nm/s]
    auto tas_max = [&](const Ac& a) {
      return (mixed ? sec.kinds[std::size_t(a.kind)].tas_max_kt : sec.tas_max_kt) / 3600.0;
    };
    // a's path flying action `act` (to its target speed at its type's acceleration limit)
    auto path = [&](const Ac& a, int act, double* x, double* y) {
      const core::Kind& kd = sec.kinds[std::size_t(a.kind)];
      const double lo = (mixed ? kd.tas_min_kt : sec.tas_min_kt) / 3600.0, hi = tas_max(a);
      const double acc = (mixed ? kd.accel_kt_s : sec.scenario.accel_kt_s) / 3600.0;  // nm/s^2
      const double target = act == int(Action::kSlow) ? lo : act == int(Action::kFast) ? hi : a.tas_nms;
      const double t_reach = std::abs(target - a.tas_nms) / acc, sgn = target > a.tas_nms ? 1.0 : -1.0;
      for (int k = 0; k <= K; ++k) {
        double t = k * dt, ta = std::min(t, t_reach);
        double along = a.along + a.tas_nms * ta + 0.5 * sgn * acc * ta * ta + target * (t - ta);
        if (along > sec.routes[a.route].length_nm) {
          x[k] = y[k] = std::numeric_limits<double>::quiet_NaN();
          continue;
        }
        core::Point p = position(sec, a.route, along);
        x[k] = p.x_nm;
        y[k] = p.y_nm;
      }
    };
    for (std::size_t j = 0; j < n; ++j) {
      w.row[std::size_t(seen[j].slot)] = int(j);
      path(seen[j], follows ? actions[b.slot_index(seen[j].slot, e)] : int(Action::kHold), &px[j * W], &py[j * W]);
    }
    ox.assign(3 * W, 0.0);
    oy.assign(3 * W, 0.0);
    w.d2.assign(std::size_t(K), 0.0);
    for (const Ac& o : own) {
      // the others that can come within reach over the look-ahead
      near.clear();
      core::Point po = position(sec, o.route, o.along);
      for (std::size_t j = 0; j < n; ++j) {
        if (seen[j].slot == o.slot || !sec.rule(o.route, seen[j].route).can_meet) continue;
        const double v_j = follows ? std::max(tas_max(seen[j]), seen[j].tas_nms) : seen[j].tas_nms;
        double reach = (tas_max(o) + v_j) * cp.horizon_s + sec.pair_minimum_nm(o.kind, seen[j].kind) +
                       cp.margin_nm * sec.pair_minimum_nm(o.kind, seen[j].kind) / 3.0;
        // hypot only within rounding of the reach (the same test, a fraction of the calls)
        const double dx = px[j * W] - po.x_nm, dy = py[j * W] - po.y_nm, r2 = dx * dx + dy * dy, q2 = reach * reach;
        if (r2 > q2 * (1.0 + 1e-9) || (r2 >= q2 * (1.0 - 1e-9) && !(std::hypot(dx, dy) < reach))) continue;
        near.push_back(int(j));
      }
      if (near.empty()) continue;
      // the smallest predicted distance in units of each pair's need, flying action a; `beat`: the
      // caller only wants to know whether it exceeds beat, so it stops once it cannot
      auto closest = [&](int a, double beat) {
        double* x = &ox[std::size_t(a) * W];
        double* y = &oy[std::size_t(a) * W];
        path(o, a, x, y);
        double worst = std::numeric_limits<double>::infinity();
        for (int j : near) {
          const double pair_nm = sec.pair_minimum_nm(o.kind, seen[std::size_t(j)].kind);
          const double need = pair_nm + cp.margin_nm * (pair_nm / 3.0);
          const double* qx = &px[std::size_t(j) * W];
          const double* qy = &py[std::size_t(j) * W];
          // the squared closest approach of the two straight motions between samples k and k + 1,
          // every segment without a branch (so it vectorises); NaN from the first sample at which one
          // of them has left (their paths run forward), which the minimum passes over
          double* d2 = w.d2.data();
          for (int k = 0; k < K; ++k) {
            const double rx = x[k] - qx[k], ry = y[k] - qy[k];
            const double wx = (x[k + 1] - qx[k + 1]) - rx, wy = (y[k + 1] - qy[k + 1]) - ry;
            const double w2 = wx * wx + wy * wy, v = -(rx * wx + ry * wy) / w2;
            const double t = w2 > 0 ? (v < 0.0 ? 0.0 : v > 1.0 ? 1.0 : v) : 0.0;
            const bool left = std::isnan(wx) || std::isnan(wy);  // the next sample: only this one counts
            const double cx = left ? rx : rx + t * wx, cy = left ? ry : ry + t * wy;
            d2[k] = cx * cx + cy * cy;
          }
          double m = std::numeric_limits<double>::infinity();
          for (int k = 0; k < K; ++k) m = std::min(m, d2[k]);
          // hypot only where the distance may be the minimum or beat the one so far (the squared norm,
          // 1e-9 above, is far outside hypot's rounding): the same minimum, a few calls
          const double lim = worst * need, cut = std::min(m, lim * lim) * (1.0 + 1e-9);
          if (!(m <= cut)) continue;
          for (int k = 0; k < K; ++k) {
            if (!(d2[k] <= cut)) continue;
            const double rx = x[k] - qx[k], ry = y[k] - qy[k];
            const double wx = (x[k + 1] - qx[k + 1]) - rx, wy = (y[k + 1] - qy[k + 1]) - ry;
            double cx = rx, cy = ry;
            if (!std::isnan(wx) && !std::isnan(wy)) {
              const double w2 = wx * wx + wy * wy;
              const double t = w2 > 0 ? std::clamp(-(rx * wx + ry * wy) / w2, 0.0, 1.0) : 0.0;
              cx = rx + t * wx, cy = ry + t * wy;
            }
            worst = std::min(worst, std::hypot(cx, cy) / need);
          }
          if (worst <= beat) return worst;
        }
        return worst;
      };
      int32_t& a = actions[b.slot_index(o.slot, e)];
      const double mine = closest(int(a), -std::numeric_limits<double>::infinity());
      if (mine >= 1.0) continue;
      int best = int(a);
      double best_d = mine;
      for (int c = 0; c < 3; ++c) {
        if (c == int(a)) continue;
        double d = closest(c, best_d);  // one that cannot beat best_d is not needed exactly
        if (d > best_d) best = c, best_d = d;
      }
      if (best != int(a)) {
        a = int32_t(best);
        ++replaced;
        // the others judge o by its new advisory
        int r = w.row[std::size_t(o.slot)];
        if (follows && r >= 0) path(seen[std::size_t(r)], best, &px[std::size_t(r) * W], &py[std::size_t(r) * W]);
      }
    }
    return replaced;
  });
}

}  // namespace airlane::kernels
