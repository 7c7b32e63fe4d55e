#include <fmt/format.h>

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
}

}  // namespace airlane::tools
