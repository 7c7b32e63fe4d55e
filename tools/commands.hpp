// the `airlane` subcommands: each registers its options and returns the callback's exit code
#pragma once
#include <CLI/CLI.hpp>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "kernels/runner.hpp"
#include "output/tables.hpp"
#include "train/policy.hpp"

namespace airlane::train {
class PolicyController;
}

namespace airlane::tools {

using namespace airlane::output;  // the tables, plots and replays the commands print and write

// set by a subcommand's callback; main returns it
extern int g_exit_code;

void add_sim(CLI::App& app);
void add_bench(CLI::App& app);
void add_scenario(CLI::App& app);
void add_train(CLI::App& app);
void add_eval(CLI::App& app);
void add_export(CLI::App& app);
void add_render(CLI::App& app);
void add_plot(CLI::App& app);
void add_capacity(CLI::App& app);
void add_robustness(CLI::App& app);
void add_safety(CLI::App& app);
void add_ceiling(CLI::App& app);

// the world a command flies in: the scenario with `--uncertainty` (a named level or a JSON
// object) patched over its own block ("" = as the scenario says)
core::Scenario in_world(core::Scenario sc, const std::string& uncertainty);
// "exact" or the uncertainty block as JSON: what every table says it was scored in
std::string world_name(const core::Scenario& sc);
// the --uncertainty option, the same on every command that flies a controller
CLI::Option* add_uncertainty_option(CLI::App* c, std::string& into);

// what capacity and robustness report per point: greedy episodes, one per instance, spread
// over the ranks of an MPI run
struct PointStats {
  double mean_goals = 0, resolution_rate = 0, los_pairs = 0, conflicted = 0, mean_delay_s = 0;
  // the cost of a flight: per aircraft fuel [kg] (NaN: no type has a model), advisories, early and late [s]
  double mean_fuel_kg = 0, mean_advisories = 0, mean_early_s = 0, mean_late_s = 0;
  double shield_rate = 0;  // actions the shield replaced per aircraft-decision (0 without one)
};
// under mpirun every rank computes a command's results and rank 0 writes its files (the others'
// stdout is /dev/null, see main.cpp): the output file, atomically, on rank 0
bool writes_files();
void write_output(const std::string& path, const std::string& content);
// "case1 | case2 | ..." : the built-in scenarios, for help texts
std::string builtin_list();
// {"fuel_kg", "advisories", "early_s", "late_s"} per aircraft (fuel null without a model)
nlohmann::json cost_json(const PointStats& p);
// --scenario (required), --policy and --baseline (repeatable), as capacity and robustness take them
void add_controller_options(CLI::App* c, std::string& scenario, std::vector<std::string>& policies,
                            std::vector<std::string>& baselines);
// the controllers a capacity or robustness run compares: every --policy (with a shield, also as
// "P + shield S"), then the baselines; none is refused naming `command`
std::vector<std::string> controller_list(const std::vector<std::string>& policies,
                                         const std::vector<std::string>& baselines, const std::string& shield,
                                         const std::string& command);
// controller: as make_flight's policy, or "P + shield rule" for P behind the shield
PointStats measure_point(const std::string& controller, const core::Scenario& sc, int episodes, uint64_t seed,
                         int threads, train::NetImpl impl);

// a controller and the sector it flies: a learned policy decides how many neighbours it observes,
// so its count replaces the scenario's
struct Flight {
  core::Sector sec;
  std::unique_ptr<kernels::Controller> ctl;
};
// policy: "hold" | "random" | "rule" | a checkpoint or exported .safetensors file (read once)
// shield: "" (none) or "rule": the controller flies behind kernels::shield_actions
Flight make_flight(const std::string& policy, core::Scenario sc, bool greedy, uint64_t seed,
                   train::NetImpl impl = train::NetImpl::kFp32, const std::string& shield = "");
// the --shield option, the same on every command that flies a controller
CLI::Option* add_shield_option(CLI::App* c, std::string& into);
// the shield around c, or nullptr
kernels::ShieldedController* shield_of(kernels::Controller* c);

// the learned-policy controller inside c, or nullptr for a baseline
airlane::train::PolicyController* policy_controller(kernels::Controller* c);

// the trajectory dump (`--dump`): one row per acting aircraft per decision step
class TrajectoryDump {
 public:
  TrajectoryDump(const std::string& path, const core::Sector& sec, int max_episode);
  void on_step(const core::BatchState& b, const int32_t* actions);
  void commit();

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

// `--dump-policy`: per acting aircraft per step, env,episode,t_s,ac, the network input in_0..in_K-1,
// then p_0,p_1,p_2 (slow / hold / fast) and value; rows of the step's decision (t_s = its start)
class PolicyDump {
 public:
  PolicyDump(const std::string& path, const core::Sector& sec, int max_episode, airlane::train::PolicyController& pc);
  void on_step(const core::BatchState& b);
  void commit();

 private:
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

}  // namespace airlane::tools
