// `airlane robustness`: controllers under each kind of uncertainty, one factor at a time (the
// others at the scenario's level): resolution, goals, LOS pairs, conflicted aircraft and delay
// per point, overlaid in one SVG panel per factor.
#include <fmt/format.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "core/io.hpp"
#include "core/scenario.hpp"
#include "core/threads.hpp"
#include "output/svg.hpp"
#include "tools/commands.hpp"

namespace airlane::tools {

namespace {

struct Sweep {
  std::string key;
  std::vector<std::string> values;  // as given: a number, lo:hi, true/false
};

// the default sweeps (issue 28): response_s x is the delay range [0, x]
const char* const kDefaultSweeps[] = {"position_sigma_nm=0,0.1,0.25,0.5,1", "response_s=0,6,12,24,36",
                                      "ignore=0,0.05,0.1,0.2,0.4", "uncooperative=0,0.05,0.1,0.2",
                                      "wind_max_kt=0,25,50,75,100"};

Sweep parse_sweep(const std::string& text) {
  std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size()) {
    throw core::InputError("--sweep: expected KEY=v1,v2,... (e.g. position_sigma_nm=0,0.25,0.5), got \"" + text + "\"");
  }
  Sweep s{text.substr(0, eq), {}};
  std::stringstream ss(text.substr(eq + 1));
  for (std::string v; std::getline(ss, v, ',');) {
    if (v.empty()) throw core::InputError("--sweep " + s.key + ": expected comma-separated values, got an empty one");
    s.values.push_back(v);
  }
  return s;
}

struct SweepPoint {
  std::string value;
  PointStats stats;
};

struct Row {
  std::string controller, factor;
  std::vector<SweepPoint> points;
};

double as_number(const std::string& v) {
  std::size_t colon = v.find(':');
  return std::stod(colon == std::string::npos ? v : v.substr(colon + 1));  // lo:hi plots at hi
}

}  // namespace

void add_robustness(CLI::App& app) {
  struct Opts {
    std::string scenario, precision = "fp32", svg, uncertainty, shield;
    std::vector<std::string> policies, baselines, sweeps;
    int episodes = 200, threads = 0;
    uint64_t seed = 2024;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  auto* c = app.add_subcommand("robustness",
                               "controllers under uncertainty, one factor at a time: resolution, goals, "
                               "LOS pairs, conflicted, delay per level");
  add_controller_options(c, o->scenario, o->policies, o->baselines);
  c->add_option("--sweep", o->sweeps,
                "KEY=v1,v2,... over one key of the uncertainty block (repeatable; a value is a number, lo:hi or "
                "true/false; response_s=x means [0, x]). Default: position_sigma_nm, response_s, ignore, "
                "uncooperative, wind_max_kt");
  add_shield_option(c, o->shield)
      ->description("rule | cpa: every --policy also behind that shield, as a controller of its own");
  add_uncertainty_option(c, o->uncertainty)
      ->description("the level of every factor not swept: exact | realistic | a JSON object (default: the scenario's)");
  c->add_option("--episodes", o->episodes, "greedy episodes per point")
      ->check(CLI::Range(1, 1 << 20))
      ->capture_default_str();
  c->add_option("--seed", o->seed)->capture_default_str();
  c->add_option("--threads", o->threads);
  c->add_option("--precision", o->precision, "the network's products: fp32 | bf16 | eigen")
      ->check(CLI::IsMember({"fp32", "bf16", "eigen"}))
      ->capture_default_str();
  c->add_flag("--json", o->json,
              "print JSON: [{controller, factor, points: [{value, resolution_rate, mean_goals, los_pairs, "
              "conflicted, mean_delay_s}]}]");
  c->add_option("-o,--out", o->svg, "write one SVG panel per factor, controllers overlaid");
  c->callback([o] {
    core::spread_threads(o->threads);  // core/threads.hpp: a busy machine
    std::vector<std::string> controllers = controller_list(o->policies, o->baselines, o->shield, "robustness");
    std::vector<Sweep> sweeps;
    if (o->sweeps.empty())
      for (const char* d : kDefaultSweeps) sweeps.push_back(parse_sweep(d));
    for (const auto& t : o->sweeps) sweeps.push_back(parse_sweep(t));
    core::Scenario base = in_world(core::load_scenario(o->scenario), o->uncertainty);
    // every point's world first, so that a bad key or value fails before anything is flown
    std::vector<std::vector<core::Scenario>> worlds;
    for (const auto& sw : sweeps) {
      worlds.emplace_back();
      for (const auto& v : sw.values)
        worlds.back().push_back(core::set_uncertainty(base, sw.key, v, "--sweep " + sw.key));
    }
    const train::NetImpl impl = train::runnable(train::parse_net_impl(o->precision, "--precision"));
    std::vector<Row> rows;
    for (const auto& name : controllers) {
      for (std::size_t f = 0; f < sweeps.size(); ++f) {
        Row r{name, sweeps[f].key, {}};
        for (std::size_t k = 0; k < sweeps[f].values.size(); ++k) {
          r.points.push_back(
              {sweeps[f].values[k], measure_point(name, worlds[f][k], o->episodes, o->seed, o->threads, impl)});
        }
        rows.push_back(std::move(r));
      }
    }
    if (!o->svg.empty()) {
      std::vector<Chart> charts;
      for (const auto& sw : sweeps) {
        Chart ch{fmt::format("{}: resolution rate against {}", base.name, sw.key), sw.key, "resolution rate", {}};
        int k = 0;
        for (const auto& r : rows) {
          if (r.factor != sw.key) continue;
          std::vector<double> x, y;
          for (const auto& p : r.points) {
            x.push_back(as_number(p.value));
            y.push_back(p.stats.resolution_rate);
          }
          ch.series.push_back({r.controller, x, y, series_color(k++), 2.0, 1.0});
        }
        charts.push_back(std::move(ch));
      }
      write_output(o->svg, svg_document(charts));
    }
    if (o->json) {
      nlohmann::json doc = nlohmann::json::array();
      for (const auto& r : rows) {
        nlohmann::json pts = nlohmann::json::array();
        for (const auto& p : r.points) {
          const PointStats& s = p.stats;
          nlohmann::json v;
          try {
            v = nlohmann::json::parse(p.value);
          } catch (const std::exception&) {
            v = p.value;  // lo:hi stays text
          }
          pts.push_back({{"value", v},
                         {"resolution_rate", s.resolution_rate},
                         {"mean_goals", s.mean_goals},
                         {"los_pairs", s.los_pairs},
                         {"conflicted", s.conflicted},
                         {"mean_delay_s", s.mean_delay_s},
                         {"cost", cost_json(s)}});
          if (r.controller.find(" + shield ") != std::string::npos)
            pts.back()["shield_intervention_rate"] = s.shield_rate;
        }
        doc.push_back(
            {{"controller", r.controller}, {"factor", r.factor}, {"world", world_name(base)}, {"points", pts}});
      }
      fmt::print("{}\n", doc.dump(2));
      return;
    }
    fmt::print("{}: {} greedy episodes per point, seed {}; factors not swept at: {}\n", base.name, o->episodes, o->seed,
               world_name(base));
    for (const auto& r : rows) {
      fmt::print("\n{} against {}\n", r.controller, r.factor);
      fmt::print("{:>10} {:>11} {:>8} {:>9} {:>10} {:>9}\n", "value", "resolution", "goals", "LOS pairs", "conflicted",
                 "delay [s]");
      for (const auto& p : r.points) {
        const PointStats& s = p.stats;
        fmt::print("{:>10} {:>11.4f} {:>8.3f} {:>9.3f} {:>10.3f} {:>9.1f}\n", p.value, s.resolution_rate, s.mean_goals,
                   s.los_pairs, s.conflicted, s.mean_delay_s);
      }
    }
    if (!o->svg.empty()) fmt::print("wrote {}\n", o->svg);
  });
}

}  // namespace airlane::tools
