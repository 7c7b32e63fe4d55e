#include "core/sector.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/atmosphere.hpp"

namespace airlane::core {

namespace {

constexpr double kEps = 1e-6;

struct Leg {
  Point a, b;
  double s0, len;
};

std::vector<Leg> legs_of(const Route& r) {
  std::vector<Leg> legs;
  double s = 0;
  for (std::size_t k = 0; k + 1 < r.waypoints.size(); ++k) {
    const Point& a = r.waypoints[k];
    const Point& b = r.waypoints[k + 1];
    double len = std::hypot(b.x_nm - a.x_nm, b.y_nm - a.y_nm);
    legs.push_back({a, b, s, len});
    s += len;
  }
  return legs;
}

double cross(double ax, double ay, double bx, double by) { return ax * by - ay * bx; }

double point_segment_distance(Point p, const Leg& l) {
  double dx = l.b.x_nm - l.a.x_nm, dy = l.b.y_nm - l.a.y_nm;
  double t = ((p.x_nm - l.a.x_nm) * dx + (p.y_nm - l.a.y_nm) * dy) / (dx * dx + dy * dy);
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(l.a.x_nm + t * dx - p.x_nm, l.a.y_nm + t * dy - p.y_nm);
}

// a meeting of two legs: a point (crossing/touch) or a shared stretch (overlap)
struct Meeting {
  bool overlap = false;
  double along_a0, along_a1, along_b0;  // overlap: [along_a0, along_a1] on a, starting at along_b0 on b
  Point p;
};

bool meet(const Leg& la, const Leg& lb, Meeting& m, const std::string& names) {
  double rx = la.b.x_nm - la.a.x_nm, ry = la.b.y_nm - la.a.y_nm;
  double sx = lb.b.x_nm - lb.a.x_nm, sy = lb.b.y_nm - lb.a.y_nm;
  double qpx = lb.a.x_nm - la.a.x_nm, qpy = lb.a.y_nm - la.a.y_nm;
  double denom = cross(rx, ry, sx, sy);
  double scale = la.len * lb.len;
  if (std::fabs(denom) < kEps * scale) {
    // parallel: overlapping only if collinear
    if (std::fabs(cross(qpx, qpy, rx, ry)) > kEps * la.len) return false;
    double rr = rx * rx + ry * ry;
    double t0 = (qpx * rx + qpy * ry) / rr;
    double t1 = t0 + (sx * rx + sy * ry) / rr;
    double lo = std::max(0.0, std::min(t0, t1)), hi = std::min(1.0, std::max(t0, t1));
    if (hi - lo < kEps) {
      if (hi - lo > -kEps) {  // touching end to end: a point
        m.overlap = false;
        m.p = {la.a.x_nm + lo * rx, la.a.y_nm + lo * ry};
        return true;
      }
      return false;
    }
    if ((sx * rx + sy * ry) < 0) {
      throw InputError(
          fmt::format("{}: share a leg in opposite directions (head-on on one path), which "
                      "this model cannot separate; expected crossing or merging routes",
                      names));
    }
    m.overlap = true;
    m.along_a0 = la.s0 + lo * la.len;
    m.along_a1 = la.s0 + hi * la.len;
    Point start{la.a.x_nm + lo * rx, la.a.y_nm + lo * ry};
    m.along_b0 = lb.s0 + std::hypot(start.x_nm - lb.a.x_nm, start.y_nm - lb.a.y_nm);
    m.p = start;
    return true;
  }
  double t = cross(qpx, qpy, sx, sy) / denom;
  double u = cross(qpx, qpy, rx, ry) / denom;
  if (t < -kEps || t > 1 + kEps || u < -kEps || u > 1 + kEps) return false;
  m.overlap = false;
  m.p = {la.a.x_nm + t * rx, la.a.y_nm + t * ry};
  return true;
}

double along_of(const std::vector<Leg>& legs, Point p) {
  // the first leg that passes through p
  for (const Leg& l : legs) {
    if (point_segment_distance(p, l) < 1e-6) return l.s0 + std::hypot(p.x_nm - l.a.x_nm, p.y_nm - l.a.y_nm);
  }
  return std::numeric_limits<double>::quiet_NaN();
}

// the kinds flown (kind 0 the scenario's own aircraft when some route has no mix), each route's
// cumulative mix, and the per-pair minima
void build_kinds(Sector& sec) {
  const Scenario& s = sec.scenario;
  bool own_flown = false;
  for (const Route& r : s.routes) own_flown = own_flown || r.mix.empty();
  const Fleet& fleet = s.fleet;
  auto fuel_of = [](Kind& k, const FuelModel& f) {
    k.fuel_known = f.known;
    if (!f.known) return;
    k.f_lo = float(f.lo);
    k.f_hi = float(f.hi);
    k.f_center = float(f.center);
    k.f_inv_scale = float(1.0 / f.scale);
    for (int i = 0; i < 5; ++i) k.f_c[i] = float(f.c[std::size_t(i)]);
  };
  if (own_flown) {  // the scenario's aircraft block: its envelope, minimum and initial speed
    Kind k;
    k.own = true;
    k.type = s.aircraft_type;
    auto t = fleet.types.find(s.aircraft_type);
    k.cls = t != fleet.types.end() ? t->second.cls : "";
    k.tas_min_kt = cas_to_tas_kt(s.cas_min_kt, s.flight_level);
    k.tas_max_kt = cas_to_tas_kt(s.cas_max_kt, s.flight_level);
    k.tas_init_kt = cas_to_tas_kt(s.initial_cas_kt, s.flight_level);
    k.accel_kt_s = s.accel_kt_s;
    k.separation_nm = s.separation_nm;
    if (t != fleet.types.end()) fuel_of(k, t->second.fuel);  // its type's fuel model, if the table has it
    sec.kinds.push_back(k);
  }
  const int first_typed = int(sec.kinds.size());
  for (const Route& r : s.routes) {
    std::vector<std::pair<int, double>> cum;
    double acc = 0;
    if (r.mix.empty()) cum.emplace_back(0, 1.0);
    for (const auto& [name, p] : r.mix) {
      int id = -1;
      for (int k = first_typed; k < sec.n_kind(); ++k)
        if (sec.kinds[std::size_t(k)].type == name) id = k;
      if (id < 0) {
        const AircraftType& a = fleet.types.at(name);
        Kind k;
        k.type = name;
        k.cls = a.cls;
        k.tas_min_kt = cas_to_tas_kt(a.cas_min_kt, s.flight_level);
        k.tas_max_kt = cas_to_tas_kt(a.cas_max_kt, s.flight_level);
        k.tas_init_kt = cas_to_tas_kt(a.cruise_cas_kt, s.flight_level);
        k.accel_kt_s = a.accel_kt_s;
        k.separation_nm = fleet.class_nm.at(a.cls);
        fuel_of(k, a.fuel);
        id = sec.n_kind();
        sec.kinds.push_back(k);
      }
      acc += p;
      cum.emplace_back(id, acc);
    }
    cum.back().second = 1.0;  // the last kind takes what rounding leaves
    sec.route_kinds.push_back(cum);
  }
  const int nk = sec.n_kind();
  sec.mixed = nk > 1;

  sec.tas_min_kt = std::numeric_limits<double>::infinity();
  sec.tas_max_kt = 0;
  for (const Kind& k : sec.kinds) {
    sec.tas_min_kt = std::min(sec.tas_min_kt, k.tas_min_kt);
    sec.tas_max_kt = std::max(sec.tas_max_kt, k.tas_max_kt);
    sec.accel_scale_kt_s = std::max(sec.accel_scale_kt_s, k.accel_kt_s);
    sec.any_fuel = sec.any_fuel || k.fuel_known;
  }
  for (int a = 0; a < nk; ++a) {
    for (int b = 0; b < nk; ++b) {
      const Kind &ka = sec.kinds[std::size_t(a)], &kb = sec.kinds[std::size_t(b)];
      // the scenario's own aircraft is separated by separation_nm (the larger with another kind);
      // typed pairs by the class table
      double m = (own_flown && (a == 0 || b == 0)) ? std::max(ka.separation_nm, kb.separation_nm)
                                                   : fleet.pair_minimum(ka.cls, kb.cls);
      sec.pair_sep_nm.push_back(m);
      sec.pair_sep2.push_back(float(m * m));
      double scale = s.separation_nm / m;
      sec.pair_scale2.push_back(float(scale * scale));
      sec.scaled = sec.scaled || m != s.separation_nm;
      sec.max_separation_nm = std::max(sec.max_separation_nm, m);
    }
  }
  if (sec.scaled && s.closest_over == ClosestOver::kNeighbours) {
    throw InputError(s.source +
                     ": reward.closest_over: expected \"all\" where pairs have minima other than "
                     "separation_nm (the reward measures every pair against its own minimum)");
  }
  sec.dist_scale_nm = Sector::kDistScaleNm * (s.separation_nm / 3.0);
  sec.sep_scale_nm = Sector::kSepScaleNm * (s.separation_nm / 3.0);
  for (double m : sec.pair_sep_nm) sec.pair_sep_feat.push_back(float(m / sec.sep_scale_nm));
}

}  // namespace

int Sector::los_bucket(int route_a, int route_b, double x_nm, double y_nm) const {
  int best = int(conflict_points.size());
  double best_d = std::numeric_limits<double>::infinity();
  int a = std::min(route_a, route_b), b = std::max(route_a, route_b);
  for (const ConflictPoint& c : conflict_points) {
    if (c.route_a != a || c.route_b != b) continue;
    double d = std::hypot(c.x_nm - x_nm, c.y_nm - y_nm);
    if (d < best_d) {
      best_d = d;
      best = c.id;
    }
  }
  return best;
}

Sector build_sector(const Scenario& s, double slot_headwind_kt) {
  Sector sec;
  sec.scenario = s;
  build_kinds(sec);
  int nr = int(s.routes.size());
  std::vector<std::vector<Leg>> legs(nr);
  for (int r = 0; r < nr; ++r) {
    legs[r] = legs_of(s.routes[r]);
    RouteGeom g;
    for (const Leg& l : legs[r]) {
      g.s0.push_back(l.s0);
      g.x0.push_back(l.a.x_nm);
      g.y0.push_back(l.a.y_nm);
      g.ux.push_back((l.b.x_nm - l.a.x_nm) / l.len);
      g.uy.push_back((l.b.y_nm - l.a.y_nm) / l.len);
      g.length_nm = l.s0 + l.len;
    }
    sec.max_route_nm = std::max(sec.max_route_nm, g.length_nm);
    sec.routes.push_back(g);
  }

  // conflict points: crossings, and merges where two routes start sharing their path
  sec.pair_rule.resize(std::size_t(nr) * nr);
  for (int a = 0; a < nr; ++a) {
    sec.pair_rule[a * nr + a].always = true;
    for (int b = a + 1; b < nr; ++b) {
      std::string names = fmt::format("{}: routes {} and {}", s.source, s.routes[a].name, s.routes[b].name);
      std::vector<Meeting> points;
      double merge_a = std::numeric_limits<double>::infinity(), merge_b = 0, merge_end = -1;
      Point merge_p{};
      double min_dist = std::numeric_limits<double>::infinity();
      for (const Leg& la : legs[a]) {
        for (const Leg& lb : legs[b]) {
          min_dist = std::min({min_dist, point_segment_distance(la.a, lb), point_segment_distance(la.b, lb),
                               point_segment_distance(lb.a, la), point_segment_distance(lb.b, la)});
          Meeting m;
          if (!meet(la, lb, m, names)) continue;
          min_dist = 0;
          if (m.overlap) {
            if (m.along_a0 < merge_a) {
              merge_a = m.along_a0;
              merge_b = m.along_b0;
              merge_p = m.p;
            }
            merge_end = std::max(merge_end, m.along_a1);
          } else {
            points.push_back(m);
          }
        }
      }
      bool merged = merge_end >= 0;
      if (merged && std::fabs(merge_end - sec.routes[a].length_nm) > 1e-6) {
        throw InputError(
            fmt::format("{}: share a stretch and then split again; expected routes that, "
                        "once joined, share the rest of their path",
                        names));
      }
      std::vector<ConflictPoint> found;
      if (merged) {
        ConflictPoint c;
        c.route_a = a;
        c.route_b = b;
        c.x_nm = merge_p.x_nm;
        c.y_nm = merge_p.y_nm;
        c.along_a_nm = merge_a;
        c.along_b_nm = merge_b;
        c.merge = true;
        found.push_back(c);
      }
      for (const Meeting& m : points) {
        double sa = along_of(legs[a], m.p);
        if (merged && sa >= merge_a - 1e-6) continue;  // part of the shared stretch
        bool dup = false;
        for (const ConflictPoint& c : found) dup |= std::hypot(c.x_nm - m.p.x_nm, c.y_nm - m.p.y_nm) < 1e-6;
        if (dup) continue;
        ConflictPoint c;
        c.route_a = a;
        c.route_b = b;
        c.x_nm = m.p.x_nm;
        c.y_nm = m.p.y_nm;
        c.along_a_nm = sa;
        c.along_b_nm = along_of(legs[b], m.p);
        found.push_back(c);
      }
      std::sort(found.begin(), found.end(), [](const auto& l, const auto& r) { return l.along_a_nm < r.along_a_nm; });
      RoutePairRule& ab = sec.pair_rule[a * nr + b];
      RoutePairRule& ba = sec.pair_rule[b * nr + a];
      ab.can_meet = ba.can_meet = min_dist < sec.max_separation_nm;
      ab.min_dist_nm = ba.min_dist_nm = min_dist;
      for (ConflictPoint& c : found) {
        c.id = int(sec.conflict_points.size());
        if (c.merge) {
          ab.always = ba.always = true;
          ab.shared_from_own_nm = ba.shared_from_other_nm = float(c.along_a_nm);
          ab.shared_from_other_nm = ba.shared_from_own_nm = float(c.along_b_nm);
        } else {
          ab.cross_along_own_nm.push_back(float(c.along_a_nm));
          ab.cross_along_other_nm.push_back(float(c.along_b_nm));
          ba.cross_along_own_nm.push_back(float(c.along_b_nm));
          ba.cross_along_other_nm.push_back(float(c.along_a_nm));
        }
        sec.conflict_points.push_back(c);
      }
    }
  }
  int n_merge = 0, n_cross = 0;
  for (ConflictPoint& c : sec.conflict_points) {
    c.label = c.merge ? fmt::format("M{}", ++n_merge) : fmt::format("I{}", ++n_cross);
    for (int r : {c.route_a, c.route_b}) {
      sec.routes[r].cp_along_nm.push_back(r == c.route_a ? c.along_a_nm : c.along_b_nm);
      sec.routes[r].cp_id.push_back(c.id);
    }
  }
  for (RouteGeom& g : sec.routes) {
    std::vector<std::size_t> order(g.cp_id.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](auto l, auto r) { return g.cp_along_nm[l] < g.cp_along_nm[r]; });
    std::vector<double> along;
    std::vector<int> id;
    for (auto i : order) {
      along.push_back(g.cp_along_nm[i]);
      id.push_back(g.cp_id[i]);
    }
    g.cp_along_nm = along;
    g.cp_id = id;
  }

  // speeds: commanded as CAS, flown as TAS at the flight level
  sec.tas_init_kt = cas_to_tas_kt(s.initial_cas_kt, s.flight_level);
  sec.n_sub = int(std::lround(s.decision_interval_s / s.substep_s));
  sec.n_own = Sector::kOwnFeatures + (s.observe_envelope ? Sector::kEnvelopeFeatures : 0);
  sec.n_obs = sec.n_own + Sector::kNeighbourFeatures * s.neighbours;

  // slots per route: the most aircraft a route can hold at once (slowest transit / shortest gap),
  // plus one for sub-step rounding of spawn times; never more than the episode's total
  for (int r = 0; r < nr; ++r) {
    RouteGeom& g = sec.routes[r];
    const Arrival& arr = s.routes[r].arrival;
    int cap = s.aircraft_per_episode;
    if (arr.kind == ArrivalKind::kChoice) {
      double gap = *std::min_element(arr.choices_s.begin(), arr.choices_s.end());
      double slowest = std::numeric_limits<double>::infinity();  // of the kinds this route flies
      for (const auto& [k, p] : sec.route_kinds[std::size_t(r)])
        slowest = std::min(slowest, sec.kinds[std::size_t(k)].tas_min_kt);
      double transit_s = g.length_nm / (slowest - slot_headwind_kt) * 3600.0;
      cap = std::min(cap, int(std::floor(transit_s / gap)) + 2);
    }
    g.first_slot = sec.n_slot;
    g.n_slot = cap;
    sec.n_slot += cap;
    for (int k = 0; k < cap; ++k) sec.slot_route.push_back(r);
    for (std::size_t k = 0; k < g.s0.size(); ++k) {
      g.f_s0.push_back(float(g.s0[k]));
      g.f_x0.push_back(float(g.x0[k]));
      g.f_y0.push_back(float(g.y0[k]));
      g.f_ux.push_back(float(g.ux[k]));
      g.f_uy.push_back(float(g.uy[k]));
    }
    for (double a : g.cp_along_nm) g.f_cp_along.push_back(float(a));
    g.f_length = float(g.length_nm);
    g.f_code = nr > 1 ? float(2.0 * r / (nr - 1) - 1.0) : 0.0f;
  }
  if (sec.n_slot > Sector::kMaxSlots) {
    throw InputError(
        fmt::format("{}: routes: need {} aircraft slots, more than the {} supported; expected "
                    "fewer routes, shorter routes or longer inter-arrival gaps",
                    s.source, sec.n_slot, Sector::kMaxSlots));
  }
  // the neighbour grid: about two slots per cell (aircraft in the air are a fraction of the slots),
  // so that a cell holds about one aircraft
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const Route& r : s.routes) {
    for (const Point& p : r.waypoints) {
      x0 = std::min(x0, p.x_nm), x1 = std::max(x1, p.x_nm);
      y0 = std::min(y0, p.y_nm), y1 = std::max(y1, p.y_nm);
    }
  }
  const double w = std::max(x1 - x0, 1e-3), h = std::max(y1 - y0, 1e-3);
  sec.grid_cell_nm = std::max(std::sqrt(w * h / std::max(1.0, 0.5 * sec.n_slot)), 1e-3);
  sec.grid_x0_nm = x0, sec.grid_y0_nm = y0;
  sec.grid_nx = int(std::ceil(w / sec.grid_cell_nm)), sec.grid_ny = int(std::ceil(h / sec.grid_cell_nm));
  sec.neighbour_grid = sec.n_slot >= Sector::kGridSlots;
  for (int i = 0; i < sec.n_slot; ++i) {
    for (int j = i + 1; j < sec.n_slot; ++j) {
      if (sec.rule(sec.slot_route[i], sec.slot_route[j]).can_meet) sec.los_pairs.emplace_back(i, j);
    }
  }
  sec.slot_los_pairs.resize(sec.n_slot);
  for (std::size_t p = 0; p < sec.los_pairs.size(); ++p) {
    sec.slot_los_pairs[sec.los_pairs[p].first].push_back(int(p));
    sec.slot_los_pairs[sec.los_pairs[p].second].push_back(int(p));
  }
  return sec;
}

}  // namespace airlane::core
