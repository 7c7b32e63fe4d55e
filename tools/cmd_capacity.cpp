// `airlane capacity`: goals, resolution, LOS and delay of controllers as the traffic gets denser
// (every route's inter-arrival gaps scaled), and the sector capacity each one reaches.
#include <fmt/format.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "core/io.hpp"
#include "core/scenario.hpp"
#include "core/sector.hpp"
#include "core/threads.hpp"
#include "output/svg.hpp"
#include "tools/commands.hpp"
#include "train/evaluate.hpp"
#include "train/policy.hpp"

namespace airlane::tools {

namespace {

struct CapacityOptions {
  std::string scenario, scales = "1,0.9,0.8,0.7,0.6,0.5,0.4", precision = "fp32", svg, uncertainty, shield;
  std::vector<std::string> policies, baselines;
  int episodes = 200, threads = 0;
  uint64_t seed = 2024;
  bool json = false;
};

struct Point {
  double scale, arrivals_per_hour;
  PointStats stats;
};

struct Curve {
  std::string controller;
  std::vector<Point> points;  // ascending arrival rate
  double capacity_per_hour = 0;
};

// the highest arrival rate at which resolution stays >= 99.9 %, walking up from the lightest traffic
double capacity_of(const std::vector<Point>& pts) {
  double cap = 0;
  for (const auto& p : pts) {
    if (p.stats.resolution_rate < 0.999) break;
    cap = p.arrivals_per_hour;
  }
  return cap;
}

Point measure(const core::Scenario& base, double scale, const std::string& controller, const CapacityOptions& o) {
  core::Scenario sc = core::scale_arrivals(base, scale);
  PointStats p = measure_point(controller, sc, o.episodes, o.seed, o.threads,
                               train::runnable(train::parse_net_impl(o.precision, "--precision")));
  return {scale, core::arrivals_per_hour(sc), p};
}

nlohmann::json to_json(const Curve& c) {
  nlohmann::json pts = nlohmann::json::array();
  for (const auto& p : c.points) {
    const PointStats& s = p.stats;
    pts.push_back({{"scale", p.scale},
                   {"arrivals_per_hour", p.arrivals_per_hour},
                   {"mean_goals", s.mean_goals},
                   {"resolution_rate", s.resolution_rate},
                   {"los_pairs", s.los_pairs},
                   {"mean_delay_s", s.mean_delay_s},
                   {"cost", cost_json(s)}});
  }
  return {{"controller", c.controller}, {"points", pts}, {"capacity_per_hour", c.capacity_per_hour}};
}

}  // namespace

void add_capacity(CLI::App& app) {
  auto o = std::make_shared<CapacityOptions>();
  auto* c = app.add_subcommand("capacity",
                               "controllers as traffic gets denser: goals, resolution, LOS, delay per "
                               "arrival rate, and the sector capacity (resolution >= 99.9 %)");
  add_controller_options(c, o->scenario, o->policies, o->baselines);
  c->add_option("--scales", o->scales, "inter-arrival gap multipliers, comma-separated")->capture_default_str();
  c->add_option("--episodes", o->episodes, "greedy episodes per point")
      ->check(CLI::Range(1, 1 << 20))
      ->capture_default_str();
  c->add_option("--seed", o->seed)->capture_default_str();
  c->add_option("--threads", o->threads);
  c->add_option("--precision", o->precision, "the network's products: fp32 | bf16 | eigen")
      ->check(CLI::IsMember({"fp32", "bf16", "eigen"}))
      ->capture_default_str();
  add_shield_option(c, o->shield)
      ->description("rule | cpa: every --policy also behind that shield, as a controller of its own");
  add_uncertainty_option(c, o->uncertainty);
  c->add_flag("--json", o->json, "print JSON (one object per controller; an array of them for several)");
  c->add_option("-o,--out", o->svg, "write the curves of all controllers, overlaid, as SVG");
  c->callback([o] {
    core::spread_threads(o->threads);  // core/threads.hpp: a busy machine
    std::vector<std::string> controllers = controller_list(o->policies, o->baselines, o->shield, "capacity");
    std::vector<double> scales = core::parse_arrival_scales(o->scales, "--scales");
    core::Scenario base = in_world(core::load_scenario(o->scenario), o->uncertainty);
    std::vector<Curve> curves;
    for (const auto& name : controllers) {
      Curve cv{name, {}, 0};
      for (double s : scales) cv.points.push_back(measure(base, s, name, *o));
      cv.capacity_per_hour = capacity_of(cv.points);
      curves.push_back(std::move(cv));
    }
    if (!o->svg.empty()) {
      Chart res{
          fmt::format("{}: resolution rate (goals / spawned)", base.name), "arrivals per hour", "resolution rate", {}};
      Chart delay{"mean delay per aircraft", "arrivals per hour", "delay [s]", {}};
      Chart los{"LOS pairs per episode", "arrivals per hour", "LOS pairs", {}};
      int k = 0;
      for (const auto& cv : curves) {
        std::vector<double> x, r, d, l;
        for (const auto& p : cv.points) {
          x.push_back(p.arrivals_per_hour);
          r.push_back(p.stats.resolution_rate);
          d.push_back(p.stats.mean_delay_s);
          l.push_back(p.stats.los_pairs);
        }
        std::string label = fmt::format("{} (capacity {:.1f}/h)", cv.controller, cv.capacity_per_hour);
        std::string color = series_color(k++);
        res.series.push_back({label, x, r, color, 2.0, 1.0});
        delay.series.push_back({cv.controller, x, d, color, 2.0, 1.0});
        los.series.push_back({cv.controller, x, l, color, 2.0, 1.0});
      }
      write_output(o->svg, svg_document({res, delay, los}));
    }
    if (o->json) {
      nlohmann::json doc = curves.size() == 1 ? to_json(curves[0]) : nlohmann::json::array();
      if (curves.size() > 1)
        for (const auto& cv : curves) doc.push_back(to_json(cv));
      fmt::print("{}\n", doc.dump(2));
      return;
    }
    fmt::print("{}: {} greedy episodes per point, seed {}, world: {}\n", base.name, o->episodes, o->seed,
               world_name(base));
    for (const auto& cv : curves) {
      fmt::print("\n{}: capacity {:.1f} arrivals/h (resolution >= 99.9 %)\n", cv.controller, cv.capacity_per_hour);
      fmt::print("{:>6} {:>10} {:>8} {:>11} {:>9} {:>9} {:>9} {:>10}\n", "scale", "arrivals/h", "goals", "resolution",
                 "LOS pairs", "delay [s]", "fuel [kg]", "advisories");
      for (const auto& p : cv.points) {
        const PointStats& s = p.stats;
        fmt::print("{:>6.2f} {:>10.1f} {:>8.3f} {:>11.4f} {:>9.3f} {:>9.1f} {:>9.1f} {:>10.2f}\n", p.scale,
                   p.arrivals_per_hour, s.mean_goals, s.resolution_rate, s.los_pairs, s.mean_delay_s, s.mean_fuel_kg,
                   s.mean_advisories);
      }
    }
    if (!o->svg.empty()) fmt::print("wrote {}\n", o->svg);
  });
}

}  // namespace airlane::tools
