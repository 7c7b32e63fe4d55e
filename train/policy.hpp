// The shared policy applied to a whole batch: compact the aircraft that need an action, run the
// network on them in parallel chunks, pick actions (greedy arg-max or sampled).
#pragma once
#include <cstdint>
#include <vector>

#include "core/batch.hpp"
#include "kernels/runner.hpp"
#include "train/dnnl_net.hpp"
#include "train/mlp.hpp"

namespace airlane::train {

inline constexpr int kChunk = kDnnlRows;  // rows per network call: activations stay in L2

// what runs the network's products: oneDNN in fp32 (the default) or bf16, or the Eigen reference
enum class NetImpl { kFp32, kBf16, kEigen };
// "fp32" | "bf16" | "eigen"; bf16 on a CPU without AVX512_BF16 runs fp32 (with a note on stderr)
// "fp32" | "bf16" | "eigen"; throws core::InputError naming `field`
NetImpl parse_net_impl(const std::string& name, const std::string& field = "precision");
// what runs here: bf16 becomes fp32 (with a note on stderr) on a CPU without AVX512_BF16
NetImpl runnable(NetImpl i);
const char* net_impl_name(NetImpl i);

class Policy {
 public:
  Policy(const NetShape& shape, int threads, NetImpl impl = NetImpl::kFp32);
  const NetShape& shape() const { return shape_; }
  int threads() const { return threads_; }
  NetImpl impl() const { return impl_; }
  std::vector<float> params;
  // out (rows x 4) = network(x), rows in parallel chunks; x and out have >= rows rows
  void infer(const MatX<float>& x, int rows, MatX<float>& out);
  // the pieces infer is made of, for callers with their own parallel region (of at most threads()
  // threads): begin_thread(t) once on each thread t, then any chunks there: out's rows r0 ..
  // r0 + n = network(n <= kChunk row-major samples at x_rows)
  void begin_thread(int t);
  void infer_chunk(int t, const float* x_rows, int n, MatX<float>& out, int r0);
  // thread t's oneDNN network (nullptr on the Eigen path), for the learner
  DnnlNet* net(int t) { return nets_.empty() ? nullptr : &nets_[t]; }

 private:
  NetShape shape_;
  int threads_;
  NetImpl impl_;
  std::vector<Workspace<float>> ws_;                    // one per thread
  std::vector<DnnlNet> nets_;                           // one per thread (oneDNN paths)
  std::vector<std::vector<float>> rows_in_, rows_out_;  // per thread: a chunk as row-major samples
  std::vector<MatX<float>> cols_in_;                    // per thread: a chunk as columns (Eigen path)
};

// what act_batch produced: the compacted inputs and outputs, for storage and logging
struct ActBatch {
  std::vector<int32_t> lane;  // slot-lane index of each row
  RowMatX<float> x;           // (n x inputs): row a is one sample, as a rollout stores it
  MatX<float> out;            // (n x 4)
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
  const Policy& policy() const { return pol_; }

 private:
  Policy& pol_;
  bool greedy_;
  uint64_t seed_;
};

}  // namespace airlane::train
