// The PPO update: K epochs over shuffled minibatches; per minibatch, advantages normalised, the
// loss and its gradient, global-norm clipping, Adam. Preallocated; no allocation after the first
// update of the largest rollout.
//
// The reduction is defined over a fixed number of shards (contiguous blocks of sector instances,
// rollout.hpp): each shard shuffles its own samples with its own keyed stream, puts the same share
// of them into every minibatch and sums its gradient chunk by chunk in a fixed order; the shards'
// partial sums are then added along a fixed binary tree over the shards (halves, split at
// lo + (hi - lo) / 2). Which thread or rank computes a shard never enters the arithmetic, so R
// ranks x T threads give the same weights bitwise for a seed and shard count.
//
// Across ranks: when every rank's block of shards is a node of that tree (R a power of two that
// divides the shards, for instance), each rank adds its subtree, and the ranks finish the tree like
// a reduce-scatter + allgather (each sums one slice of the parameters from every rank's partial:
// 2 (R - 1) / R x parameters x 4 bytes per rank and minibatch, as a ring allreduce). Otherwise every
// shard's partial is gathered (shards x parameters x 4 bytes): the same bits, more traffic.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "train/adam.hpp"
#include "train/comm.hpp"
#include "train/policy.hpp"
#include "train/ppo.hpp"
#include "train/rollout.hpp"

namespace airlane::train {

// the default shard count (TrainConfig::shards)
inline constexpr int kDefaultShards = 8;

struct UpdateConfig {
  int epochs = 4;
  int minibatch = 4096;  // samples per minibatch over all shards (the last of an epoch may be larger)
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
  // `shards` in all; this process computes its block of them (block_lo over comm's ranks); the
  // rollouts it gets hold only those shards' samples (Rollout::shard)
  Learner(Policy& pol, uint64_t seed, int shards = 1, const Comm& comm = Comm::world());
  AdamState adam;
  // advantages and returns of the rollout, then the update; lr for this update
  UpdateStats update(Rollout& ro, const UpdateConfig& cfg, float lr, float ent_coef, int64_t iteration);
  int shards() const { return n_shard_; }
  int first_shard() const { return first_; }
  int local_shards() const { return local_; }

 private:
  // shard j's (local index) gradient of minibatch mb into its block of shard_grad_
  void shard_gradient(const Rollout& ro, int j, int mb, int n_mb, const UpdateConfig& cfg, const PpoConfig& ppo);
  // every shard's `width` values (this process's at their place in `all`) gathered in shard order
  void gather_shards(std::vector<double>& all, int width);

  Policy& pol_;
  uint64_t seed_;
  const Comm& comm_;
  int n_shard_, first_, local_;
  // the gradient of the minibatch from the shards' partials (the tree above) into grad_
  void reduce_gradient();

  std::vector<int> stat_counts_;               // per rank: shards (doubles of stats = shards x width)
  std::vector<int> rank_lo_;                   // per rank + 1: its first shard
  bool subtrees_ = true;                       // every rank's block of shards is a node of the tree
  std::vector<int> slice_lo_, slices_, mine_;  // per rank: its slice of the parameters; my slice, R times
  std::vector<int> gather_counts_;             // per rank: shards x P (when not subtrees_)
  std::vector<float> grad_, shard_grad_;       // (P), (local shards x P)
  std::vector<float> recv_, all_grad_;         // (R x my slice), (shards x P) when not subtrees_
  std::vector<std::vector<int32_t>> rows_;     // per local shard: its samples, shuffled per epoch
  std::vector<double> stats_;                  // per shard, gathered
  std::vector<double> mb_mean_, mb_sd_, mb_count_;
  std::vector<double> mb_stats_;            // per shard and minibatch: count, advantage sum, sum of squares
  std::vector<int> gather_counts_doubles_;  // per rank: doubles of a gather_shards
  // per thread: a chunk's inputs, outputs, columns, workspace
  std::vector<Workspace<float>> ws_;
  std::vector<MatX<float>> x_;               // Eigen path: a chunk, samples as rows
  std::vector<std::vector<float>> xr_, io_;  // oneDNN path: a chunk as row-major samples; outputs
  // oneDNN path: smaller networks for a shard's last rows, per thread 64, 32 and 16 rows (a
  // 512-row primitive would compute a chunk of zeros for a few rows, and each shard has a tail
  // in every minibatch)
  std::vector<DnnlNet> tail_;
  std::vector<std::vector<int32_t>> act_;
  std::vector<std::vector<float>> logp_, adv_, ret_;
};

}  // namespace airlane::train
