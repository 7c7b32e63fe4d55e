// The shared policy applied to a whole batch: compact the aircraft that need an action, run the
// network on them in parallel chunks, pick actions (greedy arg-max or sampled).
#pragma once
#include <cstdint>
#include <vector>

#include "core/batch.hpp"
#include "kernels/runner.hpp"
#include "train/mlp.hpp"

namespace airlane::train {

inline constexpr int kChunk = 256;  // rows per network call: activations stay in L2

class Policy {
 public:
  Policy(const NetShape& shape, int threads);
  const NetShape& shape() const { return shape_; }
  int threads() const { return threads_; }
  std::vector<float> params;
  // out (rows x 4) = network(x), rows in parallel chunks; x and out have >= rows rows
  void infer(const MatX<float>& x, int rows, MatX<float>& out);

 private:
  NetShape shape_;
  int threads_;
  std::vector<Workspace<float>> ws_;  // one per thread
};

// what act_batch produced: the compacted inputs and outputs, for storage and logging
struct ActBatch {
  std::vector<int32_t> lane;  // slot-lane index of each row
  MatX<float> x, out;         // (n x inputs), (n x 4)
  std::vector<float> logp;    // log-probability of the chosen action
  int n = 0;
};

// actions for every active aircraft; free slots get 1. Sampling draws are keyed by (seed,
// instance, episode, decision step, slot), so they do not depend on threads or batch size.
void act_batch(Policy& pol, const core::BatchState& b, const core::Sector& sec, bool greedy, uint64_t seed,
               int32_t* actions, ActBatch& ab);

class PolicyController : public kernels::Controller {
 public:
  PolicyController(Policy& pol, bool greedy, uint64_t seed) : pol_(pol), greedy_(greedy), seed_(seed) {}
  void act(const core::BatchState& b, const core::Sector& sec, int32_t* actions) override {
    act_batch(pol_, b, sec, greedy_, seed_, actions, last);
  }
  ActBatch last;  // the rows of the latest call (for --dump-policy)

 private:
  Policy& pol_;
  bool greedy_;
  uint64_t seed_;
};

}  // namespace airlane::train
