#include "train/sectors.hpp"

#include <fmt/format.h>

#include <sstream>

#include "core/error.hpp"

namespace airlane::train {

core::Family training_family(const TrainConfig& cfg) {
  return cfg.family_file.empty() ? core::Family{} : core::load_family(cfg.family_file);
}

core::Scenario as_trained(core::Scenario s, const TrainConfig& cfg) {
  s = core::patch_scenario(s, cfg.scenario_patch, "scenario_patch");
  if (!cfg.uncertainty.empty()) s = core::patch_uncertainty(std::move(s), cfg.uncertainty, "uncertainty");
  return s;
}

std::vector<core::Scenario> training_scenarios(const TrainConfig& cfg, int64_t draw) {
  std::vector<core::Scenario> out;
  if (cfg.family == "generated") {
    core::Family f = training_family(cfg);
    for (int j = 0; j < cfg.family_sectors; ++j) {
      out.push_back(as_trained(core::generate_scenario(f, core::family_train_seed(cfg.seed, draw, j)), cfg));
    }
  } else {
    std::stringstream ss(cfg.scenario);
    std::string name;
    while (std::getline(ss, name, ',')) out.push_back(as_trained(core::load_scenario(name), cfg));
    if (out.empty()) throw core::InputError("scenario: expected a built-in name or a file");
  }
  if (cfg.arrival_scales.empty()) return out;
  // each sector at each traffic density, named after its multiplier (case1@x0.6)
  const std::vector<double> scales = core::parse_arrival_scales(cfg.arrival_scales, "arrival_scales");
  std::vector<core::Scenario> scaled;
  for (const auto& s : out) {
    for (double k : scales) {
      scaled.push_back(core::scale_arrivals(s, k));
      scaled.back().name = fmt::format("{}@x{}", s.name, k);
    }
  }
  return scaled;
}

}  // namespace airlane::train
