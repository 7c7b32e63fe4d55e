#include "core/generate.hpp"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/io.hpp"
#include "core/rng.hpp"
#include "core/sector.hpp"

namespace airlane::core {

namespace {

using nlohmann::json;
constexpr double kPi = 3.14159265358979323846;

[[noreturn]] void fail(const std::string& source, const std::string& field, const std::string& what) {
  throw InputError(fmt::format("{}: {}: {}", source, field, what));
}

double read_number(const json& v, const std::string& src, const std::string& field, double lo, double hi) {
  if (!v.is_number()) fail(src, field, fmt::format("expected a number, got {}", v.type_name()));
  double x = v.get<double>();
  if (!std::isfinite(x) || x < lo || x > hi)
    fail(src, field, fmt::format("expected a number in [{}, {}], got {}", lo, hi, x));
  return x;
}

Range read_range(const json& v, const std::string& src, const std::string& field, double lo, double hi, bool integer) {
  if (!v.is_array() || v.size() != 2) fail(src, field, "expected [lo, hi]");
  Range r{read_number(v[0], src, field + "[0]", lo, hi), read_number(v[1], src, field + "[1]", lo, hi)};
  if (r.hi < r.lo) fail(src, field, fmt::format("expected lo <= hi, got [{}, {}]", r.lo, r.hi));
  if (integer && (r.lo != std::floor(r.lo) || r.hi != std::floor(r.hi))) fail(src, field, "expected whole numbers");
  return r;
}

// directions: unit vector rotated by `deg` degrees
struct Vec {
  double x, y;
};
Vec rotate(Vec u, double deg) {
  double a = deg * kPi / 180, c = std::cos(a), s = std::sin(a);
  return {c * u.x - s * u.y, s * u.x + c * u.y};
}

// a route's position and direction at `along` nm (clamped to the route)
struct Pose {
  Point p;
  Vec u;
  int leg;
};
Pose pose_at(const Route& r, double along) {
  double s = 0;
  for (std::size_t k = 0; k + 1 < r.waypoints.size(); ++k) {
    const Point &a = r.waypoints[k], &b = r.waypoints[k + 1];
    double len = std::hypot(b.x_nm - a.x_nm, b.y_nm - a.y_nm);
    if (along <= s + len || k + 2 == r.waypoints.size()) {
      double t = std::clamp((along - s) / len, 0.0, 1.0);
      return {{a.x_nm + t * (b.x_nm - a.x_nm), a.y_nm + t * (b.y_nm - a.y_nm)},
              {(b.x_nm - a.x_nm) / len, (b.y_nm - a.y_nm) / len},
              int(k)};
    }
    s += len;
  }
  return {r.waypoints.front(), {1, 0}, 0};
}

double route_length(const Route& r) {
  double s = 0;
  for (std::size_t k = 0; k + 1 < r.waypoints.size(); ++k) {
    s += std::hypot(r.waypoints[k + 1].x_nm - r.waypoints[k].x_nm, r.waypoints[k + 1].y_nm - r.waypoints[k].y_nm);
  }
  return s;
}

double angle_deg(Vec a, Vec b) { return std::acos(std::clamp(a.x * b.x + a.y * b.y, -1.0, 1.0)) * 180 / kPi; }

class Draws {
 public:
  Draws(uint64_t seed, uint32_t attempt) : key_{seed, Stream::kGenerate}, attempt_(attempt) {}
  double uniform(double lo, double hi) { return lo + (hi - lo) * draw_uniform(key_, 0, attempt_, n_++); }
  int integer(Range r) { return int(std::floor(uniform(r.lo, r.hi + 1 - 1e-9))); }
  bool chance(double p) { return uniform(0, 1) < p; }

 private:
  RngKey key_;
  uint32_t attempt_;
  uint64_t n_ = 0;
};

Arrival draw_arrival(const Family& f, Draws& d) {
  Arrival a;
  if (d.chance(f.choice_probability)) {
    double g = std::round(d.uniform(f.choice_base_gap_s.lo, f.choice_base_gap_s.hi));
    a.kind = ArrivalKind::kChoice;
    a.choices_s = {g, g + 60, g + 120};
  } else {
    a.kind = ArrivalKind::kExponential;
    a.mean_s = std::round(d.uniform(f.exponential_mean_s.lo, f.exponential_mean_s.hi));
  }
  return a;
}

// one candidate for route r, given the routes before it
Route draw_route(const Family& f, const Scenario& s, int r, Draws& d) {
  Route rt;
  rt.name = fmt::format("R{}", r + 1);
  double len = d.uniform(f.length_nm.lo, f.length_nm.hi);
  if (r == 0) {
    Point c{d.uniform(-20, 20), d.uniform(-20, 20)};
    Vec u = rotate({1, 0}, d.uniform(0, 360));
    rt.waypoints = {{c.x_nm - u.x * len / 2, c.y_nm - u.y * len / 2}, {c.x_nm + u.x * len / 2, c.y_nm + u.y * len / 2}};
  } else {
    const Route& host = s.routes[std::size_t(d.integer({0, double(r - 1)}))];
    double host_len = route_length(host);
    double sign = d.chance(0.5) ? 1 : -1;
    if (d.chance(f.merge_probability)) {
      // join the host at M and share the rest of its path
      double sm = d.uniform(f.min_cp_from_start_nm, std::max(f.min_cp_from_start_nm, host_len - 30));
      Pose m = pose_at(host, sm);
      Vec v = rotate(m.u, sign * d.uniform(f.merge_angle_deg.lo, f.merge_angle_deg.hi));
      double approach = len - (host_len - sm);
      rt.waypoints = {{m.p.x_nm - v.x * approach, m.p.y_nm - v.y * approach}, m.p};
      for (std::size_t k = std::size_t(m.leg) + 1; k < host.waypoints.size(); ++k)
        rt.waypoints.push_back(host.waypoints[k]);
    } else {
      // cross the host at P, `a` nm after this route's start
      double sp = d.uniform(f.min_cp_from_start_nm, std::max(f.min_cp_from_start_nm, host_len - 10));
      Pose p = pose_at(host, sp);
      Vec u = rotate(p.u, sign * d.uniform(f.crossing_angle_deg.lo, f.crossing_angle_deg.hi));
      double a = d.uniform(f.min_cp_from_start_nm, std::max(f.min_cp_from_start_nm, len - 15));
      Point start{p.p.x_nm - u.x * a, p.p.y_nm - u.y * a};
      rt.waypoints = {start, {start.x_nm + u.x * len, start.y_nm + u.y * len}};
    }
  }
  rt.arrival = draw_arrival(f, d);
  return rt;
}

std::string geometry_violation(const Family& f, const Scenario& s);

// one draw: routes added one at a time, each redrawn (up to 200 times) until the sector so far is
// inside the family; may still fail (the caller checks)
Scenario draw_once(const Family& f, uint64_t seed, uint32_t attempt, int n, int aircraft) {
  Draws d(seed, attempt);
  Scenario s;
  s.name = fmt::format("generated-{}", seed);
  s.source = s.name;
  s.aircraft_per_episode = aircraft;
  for (int r = 0; r < n; ++r) {
    for (int k = 0; k < 200; ++k) {
      s.routes.push_back(draw_route(f, s, r, d));
      if (geometry_violation(f, s).empty()) break;
      if (k + 1 < 200) s.routes.pop_back();
    }
  }
  return s;
}

}  // namespace

Family parse_family(const std::string& text, const std::string& src) {
  json doc = parse_json(text, src);
  if (!doc.is_object()) fail(src, "(top level)", "expected a JSON object");
  Family f;
  static const std::vector<std::string> keys = {"routes",
                                                "box_nm",
                                                "length_nm",
                                                "crossing_angle_deg",
                                                "merge_angle_deg",
                                                "merge_probability",
                                                "min_cp_spacing_nm",
                                                "min_cp_from_start_nm",
                                                "min_start_spacing_nm",
                                                "choice_probability",
                                                "choice_base_gap_s",
                                                "exponential_mean_s",
                                                "aircraft_per_episode",
                                                "max_attempts"};
  for (auto it = doc.begin(); it != doc.end(); ++it) {
    if (std::find(keys.begin(), keys.end(), it.key()) == keys.end()) {
      std::string list;
      for (const auto& k : keys) list += (list.empty() ? "" : ", ") + k;
      fail(src, it.key(), "unknown field (expected one of: " + list + ")");
    }
  }
  auto has = [&](const char* k) { return doc.contains(k); };
  if (has("routes")) f.routes = read_range(doc["routes"], src, "routes", 1, 8, true);
  if (has("box_nm")) f.box_nm = read_number(doc["box_nm"], src, "box_nm", 20, 2000);
  if (has("length_nm")) f.length_nm = read_range(doc["length_nm"], src, "length_nm", 10, 4000, false);
  if (has("crossing_angle_deg"))
    f.crossing_angle_deg = read_range(doc["crossing_angle_deg"], src, "crossing_angle_deg", 5, 175, false);
  if (has("merge_angle_deg"))
    f.merge_angle_deg = read_range(doc["merge_angle_deg"], src, "merge_angle_deg", 5, 90, false);
  if (has("merge_probability"))
    f.merge_probability = read_number(doc["merge_probability"], src, "merge_probability", 0, 1);
  if (has("min_cp_spacing_nm"))
    f.min_cp_spacing_nm = read_number(doc["min_cp_spacing_nm"], src, "min_cp_spacing_nm", 0, 500);
  if (has("min_cp_from_start_nm"))
    f.min_cp_from_start_nm = read_number(doc["min_cp_from_start_nm"], src, "min_cp_from_start_nm", 0, 500);
  if (has("min_start_spacing_nm"))
    f.min_start_spacing_nm = read_number(doc["min_start_spacing_nm"], src, "min_start_spacing_nm", 0, 500);
  if (has("choice_probability"))
    f.choice_probability = read_number(doc["choice_probability"], src, "choice_probability", 0, 1);
  if (has("choice_base_gap_s"))
    f.choice_base_gap_s = read_range(doc["choice_base_gap_s"], src, "choice_base_gap_s", 1, 1e5, false);
  if (has("exponential_mean_s"))
    f.exponential_mean_s = read_range(doc["exponential_mean_s"], src, "exponential_mean_s", 1, 1e5, false);
  if (has("aircraft_per_episode"))
    f.aircraft_per_episode = read_range(doc["aircraft_per_episode"], src, "aircraft_per_episode", 1, 1000, true);
  if (has("max_attempts")) f.max_attempts = int(read_number(doc["max_attempts"], src, "max_attempts", 1, 1e7));
  // constraints no draw can meet
  if (f.length_nm.lo > f.box_nm * std::sqrt(2.0)) {
    fail(src, "length_nm",
         fmt::format("expected routes that fit the {} nm box (at most {:.0f} nm long), got at least {}", f.box_nm,
                     f.box_nm * std::sqrt(2.0), f.length_nm.lo));
  }
  if (f.min_cp_from_start_nm + 10 > f.length_nm.hi) {
    fail(src, "min_cp_from_start_nm",
         fmt::format("expected at most length_nm[1] - 10 = {}, got {}", f.length_nm.hi - 10, f.min_cp_from_start_nm));
  }
  if (f.routes.hi > 1 && f.merge_probability < 1 && f.crossing_angle_deg.lo > f.crossing_angle_deg.hi) {
    fail(src, "crossing_angle_deg", "expected lo <= hi");
  }
  return f;
}

Family load_family(const std::string& path) { return parse_family(read_file(path), path); }

std::string family_to_json(const Family& f) {
  auto r = [](Range x) { return json::array({x.lo, x.hi}); };
  json doc = {{"routes", r(f.routes)},
              {"box_nm", f.box_nm},
              {"length_nm", r(f.length_nm)},
              {"crossing_angle_deg", r(f.crossing_angle_deg)},
              {"merge_angle_deg", r(f.merge_angle_deg)},
              {"merge_probability", f.merge_probability},
              {"min_cp_spacing_nm", f.min_cp_spacing_nm},
              {"min_cp_from_start_nm", f.min_cp_from_start_nm},
              {"min_start_spacing_nm", f.min_start_spacing_nm},
              {"choice_probability", f.choice_probability},
              {"choice_base_gap_s", r(f.choice_base_gap_s)},
              {"exponential_mean_s", r(f.exponential_mean_s)},
              {"aircraft_per_episode", r(f.aircraft_per_episode)},
              {"max_attempts", f.max_attempts}};
  return doc.dump(2);
}

std::string family_violation(const Family& f, const Scenario& s) {
  int n = int(s.routes.size());
  if (n < f.routes.lo || n > f.routes.hi) return fmt::format("{} routes, expected {}-{}", n, f.routes.lo, f.routes.hi);
  if (s.aircraft_per_episode < f.aircraft_per_episode.lo || s.aircraft_per_episode > f.aircraft_per_episode.hi) {
    return fmt::format("{} aircraft per episode", s.aircraft_per_episode);
  }
  return geometry_violation(f, s);
}

namespace {

std::string geometry_violation(const Family& f, const Scenario& s) {
  const double eps = 1e-6, half = f.box_nm / 2 + eps;
  int n = int(s.routes.size());
  for (const Route& r : s.routes) {
    for (const Point& p : r.waypoints) {
      if (std::fabs(p.x_nm) > half || std::fabs(p.y_nm) > half) return r.name + ": waypoint outside the box";
    }
    double len = route_length(r);
    if (len < f.length_nm.lo - 1e-2 || len > f.length_nm.hi + 1e-2)
      return fmt::format("{}: length {:.1f} nm", r.name, len);
  }
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      const Point &pa = s.routes[a].waypoints.front(), &pb = s.routes[b].waypoints.front();
      if (std::hypot(pa.x_nm - pb.x_nm, pa.y_nm - pb.y_nm) < f.min_start_spacing_nm) {
        return fmt::format("{} and {} start too close", s.routes[a].name, s.routes[b].name);
      }
    }
  }
  Sector sec;
  try {
    sec = build_sector(s);
  } catch (const InputError& e) {
    return e.what();
  }
  const auto& cps = sec.conflict_points;
  for (const ConflictPoint& c : cps) {
    // directions just before the point (incoming legs) and, for crossings, through it
    Pose pa = pose_at(s.routes[c.route_a], std::max(0.0, c.along_a_nm - 1e-3));
    Pose pb = pose_at(s.routes[c.route_b], std::max(0.0, c.along_b_nm - 1e-3));
    double ang = angle_deg(pa.u, pb.u);
    Range want = c.merge ? f.merge_angle_deg : f.crossing_angle_deg;
    if (ang < want.lo - 1e-3 || ang > want.hi + 1e-3) {
      return fmt::format("{} {} at {:.1f} degrees", c.merge ? "merge" : "crossing", c.label, ang);
    }
    for (const Route& r : s.routes) {
      const Point& st = r.waypoints.front();
      if (std::hypot(c.x_nm - st.x_nm, c.y_nm - st.y_nm) < f.min_cp_from_start_nm) {
        return fmt::format("{} {:.1f} nm from the start of {}", c.label, std::hypot(c.x_nm - st.x_nm, c.y_nm - st.y_nm),
                           r.name);
      }
    }
    for (const ConflictPoint& o : cps) {
      double dist = std::hypot(c.x_nm - o.x_nm, c.y_nm - o.y_nm);
      if (dist > 1e-3 && dist < f.min_cp_spacing_nm)
        return fmt::format("{} and {} {:.1f} nm apart", c.label, o.label, dist);
    }
  }
  return "";
}

}  // namespace

Scenario generate_scenario(const Family& f, uint64_t seed) {
  // the route and aircraft counts first, so rejecting geometry does not favour fewer routes
  Draws counts(seed, 0xFFFFFFFFu);
  int n = counts.integer(f.routes), aircraft = counts.integer(f.aircraft_per_episode);
  std::string last;
  for (int attempt = 0; attempt < f.max_attempts; ++attempt) {
    Scenario s = draw_once(f, seed, uint32_t(attempt), n, aircraft);
    last = family_violation(f, s);
    if (!last.empty()) continue;
    // through the file format and the validator, exactly as `scenario check` reads it
    Scenario back = parse_scenario(scenario_to_json(s), s.name);
    build_sector(back);
    return back;
  }
  throw InputError(
      fmt::format("family: no sector of seed {} met the constraints in {} draws (last: {}); expected "
                  "looser constraints (length_nm, box_nm, min_cp_spacing_nm, angles)",
                  seed, f.max_attempts, last));
}

}  // namespace airlane::core
