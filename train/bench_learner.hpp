// the network's throughput: inference samples/s and PPO update samples/s per epoch
#pragma once
#include <cstdint>

#include "core/sector.hpp"

namespace airlane::train {

struct LearnerRates {
  double inference_samples_per_s = 0;
  double update_samples_per_s = 0;  // forward + backward + Adam, one epoch
};

LearnerRates measure_learner(const core::Sector& sec, int batch, int threads, uint64_t seed, int reps = 5);

}  // namespace airlane::train
