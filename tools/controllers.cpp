#include "core/baselines.hpp"
#include "tools/commands.hpp"

namespace airlane::tools {

std::unique_ptr<kernels::Controller> make_controller(const std::string& policy, const core::Sector& sec, bool greedy,
                                                     uint64_t seed) {
  (void)sec;
  (void)greedy;
  (void)seed;
  return std::make_unique<kernels::BaselineController>(core::parse_baseline(policy));
}

}  // namespace airlane::tools
