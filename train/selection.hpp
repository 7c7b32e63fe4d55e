// Best-checkpoint selection: a policy's greedy score on held-out seeds, screened then confirmed,
// over one sector or several (mean or worst).
#pragma once
#include <cstdint>
#include <vector>

#include "core/sector.hpp"
#include "train/config.hpp"
#include "train/policy.hpp"

namespace airlane::train {

// a policy's greedy score for best-checkpoint selection: goals first; among equals, less delay
// (cfg.select_tiebreak "fuel": less fuel per aircraft); with cfg.select_weight, goals minus that
// weight times the delay (s) or fuel (kg) per aircraft
struct SelectionScore {
  double goals = 0, los_pairs = 0, delay_s = 0, fuel_kg = 0, score = 0;
  int episodes = 0;
  bool confirmed = false;  // the confirmation episodes are included
};
// screening over cfg.select_episodes held-out episodes (seed cfg.seed + kScreenSeed); when that is a
// candidate (score >= best_so_far) and cfg.confirm_episodes > 0, scored again over all of those plus
// cfg.confirm_episodes more (seed cfg.seed + kConfirmSeed): one lucky screening cannot win
inline constexpr uint64_t kScreenSeed = 1000003, kConfirmSeed = 2000003;
SelectionScore selection_score(const core::Sector& sec, Policy& pol, const TrainConfig& cfg, double best_so_far);
// the same over several sectors: each gets select_episodes / n (confirm_episodes / n) episodes, at least
// 16; the scores are the means over sectors, or (cfg.select "worst") the lowest-scoring sector's
SelectionScore selection_score(const std::vector<const core::Sector*>& sectors, Policy& pol, const TrainConfig& cfg,
                               double best_so_far);

}  // namespace airlane::train
