#include <fmt/format.h>

#include "core/generate.hpp"
#include "core/io.hpp"
#include "core/scenario.hpp"
#include "core/sector.hpp"
#include "tools/commands.hpp"

namespace airlane::tools {

void add_scenario(CLI::App& app) {
  auto* sc = app.add_subcommand("scenario", "inspect scenario files");
  sc->require_subcommand(1);
  auto* check = sc->add_subcommand("check", "validate a scenario file (exit 2 with the field on error)");
  auto file = std::make_shared<std::string>();
  check->add_option("FILE", *file, "scenario JSON file or built-in name")->required();
  check->callback([file] {
    core::Scenario s = core::load_scenario(*file);
    core::Sector sec = core::build_sector(s);
    fmt::print("{}: ok: scenario \"{}\", {} routes, {} conflict points, {} aircraft slots, {} aircraft per episode\n",
               *file, s.name, sec.n_route(), sec.conflict_points.size(), sec.n_slot, s.aircraft_per_episode);
    for (const auto& k : sec.kinds) {
      auto t = s.fleet.types.find(k.type);
      const core::FuelModel* fm = t != s.fleet.types.end() && k.fuel_known ? &t->second.fuel : nullptr;
      fmt::print("  {} {}: {} nm minimum, TAS {:.1f}-{:.1f} kt (nominal {:.1f}), {} kt/s, fuel {}\n",
                 k.own ? "aircraft" : "type", k.type, k.separation_nm, k.tas_min_kt, k.tas_max_kt, k.tas_init_kt,
                 k.accel_kt_s,
                 fm ? fmt::format("fit within {:.2f} % of its table{}", 100 * fm->max_rel_error,
                                  fm->substitute ? " (a substitute table)" : "")
                    : std::string("not modelled"));
    }
    for (const auto& c : sec.conflict_points) {
      fmt::print("  {} {} of {} and {} at ({:.2f}, {:.2f}) nm, {:.2f} / {:.2f} nm along\n", c.label,
                 c.merge ? "merge" : "crossing", s.routes[c.route_a].name, s.routes[c.route_b].name, c.x_nm, c.y_nm,
                 c.along_a_nm, c.along_b_nm);
    }
  });
  auto* show = sc->add_subcommand("show", "print a scenario (e.g. a built-in) as a JSON file");
  auto name = std::make_shared<std::string>();
  show->add_option("NAME", *name, "built-in name or file")->required();
  show->callback([name] { fmt::print("{}\n", core::scenario_to_json(core::load_scenario(*name))); });

  struct GenOpts {
    uint64_t seed = 1;
    std::string routes, family, out;
    bool show_family = false;
  };
  auto g = std::make_shared<GenOpts>();
  auto* gen = sc->add_subcommand("generate", "draw a sector from the family (README, \"Generated sectors\")");
  gen->add_option("--seed", g->seed, "which sector of the family")->capture_default_str();
  gen->add_option("--routes", g->routes, "number of routes, N or LO-HI (default: the family's, 2-5)");
  gen->add_option("--family", g->family, "family file (JSON; keys as printed by --show-family)");
  gen->add_flag("--show-family", g->show_family, "print the family (defaults and --family) as JSON and exit");
  gen->add_option("-o,--out", g->out, "write the scenario here (default: stdout)");
  gen->callback([g] {
    core::Family fam = g->family.empty() ? core::Family{} : core::load_family(g->family);
    if (!g->routes.empty()) {
      int lo = 0, hi = 0;
      char dash = 0, extra = 0;
      int n = std::sscanf(g->routes.c_str(), "%d%c%d%c", &lo, &dash, &hi, &extra);
      if (n == 1) hi = lo;
      if (!((n == 1) || (n == 3 && dash == '-')) || lo < 1 || hi < lo || hi > 8) {
        throw core::InputError("--routes: expected N or LO-HI with 1 <= LO <= HI <= 8, got \"" + g->routes + "\"");
      }
      fam.routes = {double(lo), double(hi)};
    }
    if (g->show_family) {
      fmt::print("{}\n", core::family_to_json(fam));
      return;
    }
    std::string text = core::scenario_to_json(core::generate_scenario(fam, g->seed)) + "\n";
    if (g->out.empty())
      fmt::print("{}", text);
    else
      write_output(g->out, text);
  });
}

}  // namespace airlane::tools
