#include <fmt/format.h>

#include "kernels/control.hpp"
#include "core/scenario.hpp"
#include "tools/commands.hpp"
#include "train/evaluate.hpp"

namespace airlane::tools {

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

// a name that is not a file: a baseline (or a bad name, which make_controller reports)
bool names_a_baseline(const std::string& name) {
  return name.find('/') == std::string::npos && name.find('.') == std::string::npos;
}

}  // namespace

core::Sector sector_for(core::Scenario sc, const std::string& controller) {
  if (names_a_baseline(controller)) return core::build_sector(sc);
  return core::build_sector(train::observed_by(std::move(sc), train::load_policy(controller, 0).policy->shape()));
}

std::unique_ptr<kernels::Controller> make_controller(const std::string& policy, const core::Sector& sec, bool greedy,
                                                     uint64_t seed, train::NetImpl impl) {
  if (policy == "hold" || policy == "random" || policy == "rule") {
    return std::make_unique<kernels::BaselineController>(kernels::parse_baseline(policy));
  }
  if (names_a_baseline(policy)) {
    throw core::InputError("--policy: unknown baseline \"" + policy + "\" (expected hold, random, rule, a checkpoint or a .safetensors file)");
  }
  auto lp = train::load_policy(policy, 0, impl);
  train::NetShape want = train::shape_for(sec);
  if (lp.policy->shape().nb != want.nb) {
    throw core::InputError(fmt::format("{}: observes {} neighbour features, scenario {} gives {}", policy,
                                            lp.policy->shape().nb, sec.scenario.name, want.nb));
  }
  return std::make_unique<CheckpointController>(std::move(lp), greedy, seed);
}

train::PolicyController* policy_controller(kernels::Controller* c) {
  auto* cc = dynamic_cast<CheckpointController*>(c);
  return cc ? &cc->inner() : nullptr;
}

}  // namespace airlane::tools
