// `airlane ceiling`: the resolution no speed-advisory controller can beat in an uncertain world
// (kernels/ceiling.hpp), and, with --check, controllers flown in that world beside it: each must
// lose every pair the bound calls unavoidable.
#include <fmt/format.h>

#include <nlohmann/json.hpp>
#include <set>

#include "core/scenario.hpp"
#include "core/threads.hpp"
#include "kernels/ceiling.hpp"
#include "tools/commands.hpp"

namespace airlane::tools {

void add_ceiling(CLI::App& app) {
  struct Opts {
    std::string scenario, uncertainty, shield, precision = "fp32";
    std::vector<std::string> checks;
    int episodes = 200, threads = 0;
    uint64_t seed = 2024;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  auto* c =
      app.add_subcommand("ceiling",
                         "the loss-of-separation pairs no speed advisory can avoid (two uncooperative aircraft; an "
                         "uncooperative aircraft and one that neither maximum nor minimum cruise saves; two "
                         "cooperative aircraft that neither pair of opposite extremes saves), so the highest "
                         "resolution rate any controller can reach");
  c->add_option("--scenario", o->scenario, builtin_list() + " | FILE.json")->required();
  add_uncertainty_option(c, o->uncertainty);
  c->add_option("--episodes", o->episodes, "episodes, one per instance (as eval, capacity and robustness fly them)")
      ->check(CLI::Range(1, 1 << 20))
      ->capture_default_str();
  c->add_option("--seed", o->seed)->capture_default_str();
  c->add_option("--threads", o->threads, "OpenMP threads (0 = all)");
  c->add_option("--check", o->checks,
                "also fly this controller (rule | hold | random | a checkpoint; repeatable) in the world and "
                "count the unavoidable pairs it avoided: any is a contradiction (exit 1)");
  add_shield_option(c, o->shield)->description("fly every checked --check policy behind this shield (rule | cpa)");
  c->add_option("--precision", o->precision, "a checked policy's products: fp32 | bf16 | eigen")
      ->check(CLI::IsMember({"fp32", "bf16", "eigen"}))
      ->capture_default_str();
  c->add_flag("--json", o->json,
              "print JSON: {scenario, world, episodes, seed, flights, unavoidable_pairs: {both_uncooperative, "
              "one_uncooperative, both_cooperative}, unavoidable_aircraft, resolution_ceiling, checks: [{controller, "
              "resolution_rate, unavoidable_lost, unavoidable_avoided, episodes_not_compared}]}");
  c->callback([o] {
    core::spread_threads(o->threads);  // core/threads.hpp: a busy machine
    const core::Scenario world = in_world(core::load_scenario(o->scenario), o->uncertainty);
    kernels::RunOptions ro;
    ro.envs = o->episodes;
    ro.episodes = 1;
    ro.seed = o->seed;
    ro.threads = o->threads;
    const kernels::Ceiling ceil = kernels::resolution_ceiling(world, ro);
    const train::NetImpl impl = train::runnable(train::parse_net_impl(o->precision, "--precision"));
    nlohmann::json checks = nlohmann::json::array();
    int64_t contradictions = 0;
    for (const auto& name : o->checks) {
      const bool learned = name != "rule" && name != "hold" && name != "random";
      auto [sec, ctl] = make_flight(name, world, true, o->seed, impl, learned ? o->shield : "");
      kernels::RunOptions rc = ro;
      rc.los_events = true;
      rc.flights = false;
      const auto eps = kernels::run_episodes(sec, *ctl, rc);
      int64_t lost = 0, avoided = 0, goals = 0, spawned = 0, delayed = 0;
      for (std::size_t k = 0; k < eps.size(); ++k) {
        goals += eps[k].m.goals;
        spawned += eps[k].m.spawned;
        // an arrival that waited for a slot (its route full in a headwind) shifts the ids of later
        // aircraft: that episode's flights are not the ceiling's, so it is not compared
        delayed += eps[k].m.spawn_delayed > 0;
        if (eps[k].m.spawn_delayed > 0) continue;
        std::set<std::pair<int32_t, int32_t>> got;
        for (const auto& v : eps[k].los) got.insert(std::minmax(v.id_a, v.id_b));
        for (const auto& p : ceil.pairs[k]) (got.count(p) ? lost : avoided)++;
      }
      contradictions += avoided;
      const std::string label = learned && !o->shield.empty() ? name + " + shield " + o->shield : name;
      checks.push_back({{"controller", label},
                        {"resolution_rate", spawned > 0 ? double(goals) / double(spawned) : 0.0},
                        {"unavoidable_lost", lost},
                        {"unavoidable_avoided", avoided},
                        {"episodes_not_compared", delayed}});
    }
    if (o->json) {
      nlohmann::json doc = {{"scenario", world.name},
                            {"world", world_name(world)},
                            {"episodes", ceil.episodes},
                            {"seed", o->seed},
                            {"flights", ceil.flights},
                            {"unavoidable_pairs",
                             {{"both_uncooperative", ceil.pairs_both},
                              {"one_uncooperative", ceil.pairs_one},
                              {"both_cooperative", ceil.pairs_coop}}},
                            {"unavoidable_aircraft", ceil.aircraft},
                            {"resolution_ceiling", ceil.resolution()},
                            {"checks", checks}};
      fmt::print("{}\n", doc.dump(2));
    } else {
      fmt::print("{} ({}), {} episodes from seed {}: {} flights\n", world.name, world_name(world), ceil.episodes,
                 o->seed, ceil.flights);
      fmt::print(
          "unavoidable LOS pairs: {} of two uncooperative aircraft, {} of one, {} of two cooperative; {} "
          "aircraft in them\n",
          ceil.pairs_both, ceil.pairs_one, ceil.pairs_coop, ceil.aircraft);
      fmt::print("resolution ceiling: {:.4f} (no speed-advisory controller resolves more)\n", ceil.resolution());
      for (const auto& ck : checks) {
        fmt::print("  {}: resolution {:.4f}, unavoidable pairs lost {}, avoided {}{}\n",
                   ck["controller"].get<std::string>(), ck["resolution_rate"].get<double>(),
                   ck["unavoidable_lost"].get<int64_t>(), ck["unavoidable_avoided"].get<int64_t>(),
                   ck["episodes_not_compared"].get<int64_t>() > 0
                       ? fmt::format(" ({} episodes not compared: an arrival waited for a slot)",
                                     ck["episodes_not_compared"].get<int64_t>())
                       : std::string());
      }
    }
    if (contradictions > 0) {
      fmt::print(stderr, "ceiling: {} unavoidable pairs were avoided by a checked controller: the bound is wrong\n",
                 contradictions);
      g_exit_code = 1;
    }
  });
}

}  // namespace airlane::tools
