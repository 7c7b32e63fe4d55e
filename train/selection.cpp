#include "train/selection.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "train/evaluate.hpp"

namespace airlane::train {

SelectionScore selection_score(const core::Sector& sec, Policy& pol, const TrainConfig& cfg, double best_so_far) {
  return selection_score(std::vector<const core::Sector*>{&sec}, pol, cfg, best_so_far);
}

SelectionScore selection_score(const std::vector<const core::Sector*>& sectors, Policy& pol, const TrainConfig& cfg,
                               double best_so_far) {
  // per sector, then the mean over sectors or the worst sector (each sector's episodes split evenly)
  const int n_sec = int(sectors.size());
  const int screen = std::max(16, cfg.select_episodes / n_sec), confirm = std::max(16, cfg.confirm_episodes / n_sec);
  const bool by_fuel = cfg.select_tiebreak == "fuel";
  // as a tiebreak the weight is far below a goal's worth: 100 s late or 1,000 kg per aircraft cost 0.01 goals
  const double weight = cfg.select_weight > 0 ? cfg.select_weight : by_fuel ? 1e-5 : 1e-4;
  auto score_of = [by_fuel, weight](std::vector<kernels::EpisodeRecord>& eps, bool confirmed) {
    SelectionScore s;
    for (const auto& r : eps) {
      s.goals += r.m.goals;
      s.los_pairs += r.m.los_pairs;
      s.delay_s += r.m.mean_delay_s();
      s.fuel_kg += r.m.mean_fuel_kg();
    }
    s.episodes = int(eps.size());
    s.goals /= s.episodes;
    s.los_pairs /= s.episodes;
    s.delay_s /= s.episodes;
    s.fuel_kg /= s.episodes;
    s.score = s.goals - weight * (by_fuel ? s.fuel_kg : std::max(0.0, s.delay_s));
    s.confirmed = confirmed;
    return s;
  };
  const bool worst = cfg.select == "worst";
  auto combine = [&](const std::vector<SelectionScore>& v, bool confirmed) {
    SelectionScore m;
    if (worst) {
      // the lowest-scoring sector's figures (the first of equals), over all sectors' episodes
      m = *std::min_element(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.score < b.score; });
      m.episodes = 0;
      for (const auto& s : v) m.episodes += s.episodes;
    } else {
      for (const auto& s : v) {
        m.goals += s.goals / n_sec, m.los_pairs += s.los_pairs / n_sec, m.delay_s += s.delay_s / n_sec;
        m.fuel_kg += s.fuel_kg / n_sec;
        m.score += s.score / n_sec, m.episodes += s.episodes;
      }
    }
    m.confirmed = confirmed;
    return m;
  };
  const bool one = n_sec == 1;
  // a policy trained behind a shield is selected as it will fly: behind it
  const std::optional<kernels::Shield> shield = training_shield(cfg);
  std::vector<std::vector<kernels::EpisodeRecord>> eps(sectors.size());
  std::vector<SelectionScore> per(sectors.size());
  for (int k = 0; k < n_sec; ++k) {
    eps[k] = evaluate_policy(*sectors[k], pol, one ? cfg.select_episodes : screen, cfg.seed + kScreenSeed, true,
                             cfg.threads, shield);
    per[k] = score_of(eps[k], false);
  }
  SelectionScore s = combine(per, false);
  if (s.score < best_so_far || cfg.confirm_episodes <= 0) return s;
  for (int k = 0; k < n_sec; ++k) {
    auto more = evaluate_policy(*sectors[k], pol, one ? cfg.confirm_episodes : confirm, cfg.seed + kConfirmSeed, true,
                                cfg.threads, shield);
    eps[k].insert(eps[k].end(), more.begin(), more.end());
    per[k] = score_of(eps[k], true);
  }
  SelectionScore c = combine(per, true);
  // the logged evaluation stays the screening's, comparable across iterations
  c.goals = s.goals, c.los_pairs = s.los_pairs, c.delay_s = s.delay_s, c.fuel_kg = s.fuel_kg;
  return c;
}

}  // namespace airlane::train
