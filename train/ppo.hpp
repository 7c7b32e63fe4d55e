// PPO's clipped surrogate (Schulman et al. 2017) with value loss and entropy bonus, as the paper's
// A2C-with-PPO-loss; advantages by GAE(lambda) over linked per-aircraft trajectories
// (lambda = 1: the paper's Monte-Carlo / n-step returns).
#pragma once
#include <cstdint>
#include <vector>

#include "train/mlp.hpp"

namespace airlane::train {

struct PpoConfig {
  float clip = 0.2f;       // ratio clip epsilon
  float vf_coef = 0.5f;    // value loss weight (loss 0.5 (V - R)^2)
  float ent_coef = 0.01f;  // entropy bonus weight
};

struct PpoStats {
  double policy_loss = 0, value_loss = 0, entropy = 0, approx_kl = 0, clip_frac = 0;
  double n = 0;
  void add(const PpoStats& o) {
    policy_loss += o.policy_loss;
    value_loss += o.value_loss;
    entropy += o.entropy;
    approx_kl += o.approx_kl;
    clip_frac += o.clip_frac;
    n += o.n;
  }
};

// per-sample loss on `rows` outputs (logits, value); writes d(loss)/d(out) scaled by `weight`
// (1 / minibatch size) into ws.d_out and sums the unweighted terms into stats; returns the
// weighted loss
template <class S>
double ppo_loss_grad(const PpoConfig& cfg, Workspace<S>& ws, int rows, const int32_t* action, const float* logp_old,
                     const float* adv, const float* ret, double weight, PpoStats& stats);

// log-softmax of a row of logits: logp[k]; returns nothing, writes `actions` values
template <class S>
void log_softmax(const S* logits, int actions, S* logp);

// GAE over transitions stored in time order. next[k]: the same aircraft's next transition (-1:
// none in this rollout); terminal[k]: the aircraft left (no bootstrap); boot[k]: V of the state
// after k, used when k is the last of its aircraft in the rollout and not terminal.
void compute_gae(std::size_t n, const int32_t* next, const uint8_t* terminal, const float* reward, const float* value,
                 const float* boot, float gamma, float lambda, float* adv, float* ret);

}  // namespace airlane::train
