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

}  // namespace

Flight make_flight(const std::string& policy, core::Scenario sc, bool greedy, uint64_t seed, train::NetImpl impl) {
  if (policy == "hold" || policy == "random" || policy == "rule") {
    return {core::build_sector(sc), std::make_unique<kernels::BaselineController>(kernels::parse_baseline(policy))};
  }
  if (policy.find('/') == std::string::npos && policy.find('.') == std::string::npos) {
    throw core::InputError("--policy: unknown baseline \"" + policy + "\" (expected hold, random, rule, a checkpoint or a .safetensors file)");
  }
  auto lp = train::load_policy(policy, 0, impl);
  core::Sector sec = core::build_sector(train::observed_by(std::move(sc), lp.policy->shape()));
  return {std::move(sec), std::make_unique<CheckpointController>(std::move(lp), greedy, seed)};
}

train::PolicyController* policy_controller(kernels::Controller* c) {
  auto* cc = dynamic_cast<CheckpointController*>(c);
  return cc ? &cc->inner() : nullptr;
}

}  // namespace airlane::tools
