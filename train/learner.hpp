// The PPO update: K epochs over shuffled minibatches; per minibatch, advantages normalised, the
// loss and its gradient in parallel chunks (thread-local gradients summed in thread order, so one
// thread count gives one exact result), global-norm clipping, Adam. Preallocated; no allocation
// after the first update of the largest rollout.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "train/adam.hpp"
#include "train/policy.hpp"
#include "train/ppo.hpp"
#include "train/rollout.hpp"

namespace airlane::train {

struct UpdateConfig {
  int epochs = 4;
  int minibatch = 4096;  // samples per minibatch (the last of an epoch may be larger)
  float gamma = 0.99f, lambda = 0.95f;
  bool normalize_adv = true;
  double max_grad_norm = 0.5;
  PpoConfig ppo;
  AdamConfig adam;
};

struct UpdateStats {
  PpoStats ppo;
  double grad_norm = 0;      // mean pre-clip norm over minibatches
  double explained_var = 0;  // of the value targets by the values at collection
  std::string nonfinite;     // where a NaN/inf appeared ("" = none)
  int minibatches = 0;
};

class Learner {
 public:
  Learner(Policy& pol, uint64_t seed);
  AdamState adam;
  // advantages and returns of the rollout, then the update; lr for this update
  UpdateStats update(Rollout& ro, const UpdateConfig& cfg, float lr, float ent_coef, int64_t iteration);
  // one minibatch's mean loss and gradient (into grad()), used by the update and by tests
  double loss_and_grad(const Rollout& ro, const int32_t* rows, int n, const UpdateConfig& cfg, const PpoConfig& ppo,
                       PpoStats& st);
  const std::vector<float>& grad() const { return grad_; }

 private:
  Policy& pol_;
  uint64_t seed_;
  std::vector<float> grad_;
  std::vector<std::vector<float>> thread_grad_;
  std::vector<Workspace<float>> ws_;
  std::vector<PpoStats> thread_stats_;
  std::vector<double> thread_loss_;
  MatX<float> x_;                             // the minibatch, Eigen path
  std::vector<float> xr_;                     // the minibatch as row-major samples, oneDNN path
  std::vector<std::vector<float>> chunk_io_;  // per thread: a chunk's outputs / output gradients
  std::vector<int32_t> perm_, act_;
  std::vector<float> logp_, adv_, ret_;
};

}  // namespace airlane::train
