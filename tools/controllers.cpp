#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "core/io.hpp"
#include "core/scenario.hpp"
#include "kernels/control.hpp"
#include "tools/commands.hpp"
#include "train/comm.hpp"
#include "train/evaluate.hpp"

namespace airlane::tools {

bool writes_files() { return train::Comm::world().root(); }

void write_output(const std::string& path, const std::string& content) {
  if (writes_files()) core::write_file_atomic(path, content);
}

namespace {

// a checkpoint's policy; owns the network
class CheckpointController : public kernels::Controller {
 public:
  CheckpointController(train::LoadedPolicy lp, bool greedy, uint64_t seed)
      : lp_(std::move(lp)), ctl_(*lp_.policy, greedy, seed) {}
  void act(const core::BatchState& b, const core::Sector& sec, int32_t* actions) override { ctl_.act(b, sec, actions); }
  train::PolicyController& inner() { return ctl_; }

 private:
  train::LoadedPolicy lp_;
  train::PolicyController ctl_;
};

}  // namespace

namespace {

Flight unshielded(const std::string& policy, core::Scenario sc, bool greedy, uint64_t seed, train::NetImpl impl) {
  if (policy == "hold" || policy == "random" || policy == "rule") {
    return {core::build_sector(sc), std::make_unique<kernels::BaselineController>(kernels::parse_baseline(policy))};
  }
  if (policy.find('/') == std::string::npos && policy.find('.') == std::string::npos) {
    throw core::InputError("--policy: unknown baseline \"" + policy +
                           "\" (expected hold, random, rule, a checkpoint or a .safetensors file)");
  }
  auto lp = train::load_policy(policy, 0, impl);
  core::Sector sec = core::build_sector(train::observed_by(std::move(sc), lp.policy->shape()));
  return {std::move(sec), std::make_unique<CheckpointController>(std::move(lp), greedy, seed)};
}

}  // namespace

Flight make_flight(const std::string& policy, core::Scenario sc, bool greedy, uint64_t seed, train::NetImpl impl,
                   const std::string& shield) {
  const kernels::Shield which = shield.empty() ? kernels::Shield::kRule : kernels::parse_shield(shield, "--shield");
  Flight f = unshielded(policy, std::move(sc), greedy, seed, impl);
  if (!shield.empty()) f.ctl = std::make_unique<kernels::ShieldedController>(std::move(f.ctl), which);
  return f;
}

CLI::Option* add_shield_option(CLI::App* c, std::string& into) {
  return c->add_option("--shield", into,
                       "rule: where the rule's conflict test says an aircraft must yield, an advisory that does not "
                       "slow it is replaced by the rule's (and, where pilots may not follow, the rule's speed-up where "
                       "it gives way); cpa: where the advisory's predicted closest approach over "
                       "240 s is below the minimum + 1 nm, the safest of the three actions replaces it (runtime "
                       "assurance; docs/model.md, \"Shield\")");
}

kernels::ShieldedController* shield_of(kernels::Controller* c) { return dynamic_cast<kernels::ShieldedController*>(c); }

core::Scenario in_world(core::Scenario sc, const std::string& uncertainty) {
  if (uncertainty.empty()) return sc;
  return core::patch_uncertainty(std::move(sc), uncertainty, "--uncertainty");
}

std::string world_name(const core::Scenario& sc) {
  return sc.uncertainty.any() ? "uncertainty " + core::uncertainty_to_json(sc.uncertainty) : std::string("exact");
}

CLI::Option* add_uncertainty_option(CLI::App* c, std::string& into) {
  return c->add_option("--uncertainty", into,
                       "the world flown in: exact | realistic | a JSON object of the scenario's uncertainty block, "
                       "patched over the scenario's own (docs/model.md, \"Uncertainty\")");
}

void add_controller_options(CLI::App* c, std::string& scenario, std::vector<std::string>& policies,
                            std::vector<std::string>& baselines) {
  c->add_option("--scenario", scenario, "built-in name or scenario file")->required();
  c->add_option("--policy", policies, "checkpoint or exported .safetensors file (repeatable)");
  c->add_option("--baseline", baselines, "rule | hold | random (repeatable)")
      ->check(CLI::IsMember({"rule", "hold", "random"}));
}

std::vector<std::string> controller_list(const std::vector<std::string>& policies,
                                         const std::vector<std::string>& baselines, const std::string& shield,
                                         const std::string& command) {
  std::vector<std::string> out;
  for (const auto& p : policies) {
    out.push_back(p);
    if (!shield.empty()) out.push_back(p + " + shield " + shield);
  }
  out.insert(out.end(), baselines.begin(), baselines.end());
  if (out.empty()) throw core::InputError(command + ": expected --policy CKPT or --baseline rule|hold");
  return out;
}

PointStats measure_point(const std::string& controller, const core::Scenario& sc, int episodes, uint64_t seed,
                         int threads, train::NetImpl impl) {
  // "P + shield rule" names P behind the shield (how capacity and robustness list both)
  std::string policy = controller, shield;
  const std::string tag = " + shield ";
  if (std::size_t at = controller.rfind(tag); at != std::string::npos) {
    policy = controller.substr(0, at);
    shield = controller.substr(at + tag.size());
  }
  auto [sec, ctl] = make_flight(policy, sc, true, seed, impl, shield);
  kernels::RunOptions ro;
  ro.envs = episodes;
  ro.episodes = 1;
  ro.seed = seed;
  ro.threads = threads;
  auto eps = train::run_episodes_spread(sec, *ctl, ro);
  PointStats p;
  double spawned = 0, goals = 0;
  for (const auto& e : eps) {
    goals += e.m.goals;
    spawned += e.m.spawned;
    p.los_pairs += e.m.los_pairs;
    p.conflicted += e.m.conflicted;
    p.mean_delay_s += e.m.mean_delay_s();
    p.mean_fuel_kg += e.m.mean_fuel_kg();
    p.mean_advisories += e.m.mean_advisories();
    p.mean_early_s += e.m.mean_early_s();
    p.mean_late_s += e.m.mean_late_s();
  }
  double n = double(eps.size());
  p.mean_goals = goals / n;
  p.resolution_rate = spawned > 0 ? goals / spawned : 0.0;
  p.los_pairs /= n;
  p.conflicted /= n;
  p.mean_delay_s /= n;
  p.mean_fuel_kg = sec.any_fuel ? p.mean_fuel_kg / n : std::numeric_limits<double>::quiet_NaN();
  p.mean_advisories /= n;
  p.mean_early_s /= n;
  p.mean_late_s /= n;
  if (auto* sh = shield_of(ctl.get())) p.shield_rate = sh->rate();
  return p;
}

std::string builtin_list() {
  std::string out;
  for (const auto& n : core::builtin_scenario_names()) out += (out.empty() ? "" : " | ") + n;
  return out;
}

nlohmann::json cost_json(const PointStats& p) {
  return {{"fuel_kg", std::isnan(p.mean_fuel_kg) ? nlohmann::json() : nlohmann::json(p.mean_fuel_kg)},
          {"advisories", p.mean_advisories},
          {"early_s", p.mean_early_s},
          {"late_s", p.mean_late_s}};
}

train::PolicyController* policy_controller(kernels::Controller* c) {
  if (auto* sh = shield_of(c)) c = &sh->inner();
  auto* cc = dynamic_cast<CheckpointController*>(c);
  return cc ? &cc->inner() : nullptr;
}

}  // namespace airlane::tools
