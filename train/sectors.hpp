// The sectors a training flies: the listed or generated ones, patched by the config, at each
// arrival scale.
#pragma once
#include <cstdint>
#include <vector>

#include "core/generate.hpp"
#include "core/scenario.hpp"
#include "train/config.hpp"

namespace airlane::train {

// a sector as the config trains (and evaluates) it: the scenario patch, then the uncertainty
core::Scenario as_trained(core::Scenario s, const TrainConfig& cfg);

// the sectors trained on during family draw `draw` (0 when not a family run): the listed or drawn
// ones, with the config's reward and observation, each at every arrival scale when there are any
std::vector<core::Scenario> training_scenarios(const TrainConfig& cfg, int64_t draw);
// the family of a family=generated run (its family_file, or the documented one)
core::Family training_family(const TrainConfig& cfg);

}  // namespace airlane::train
