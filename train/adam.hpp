// Adam (Kingma & Ba 2015, PyTorch's form) and global gradient-norm clipping over flat buffers
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace airlane::train {

struct AdamConfig {
  float lr = 3e-4f, beta1 = 0.9f, beta2 = 0.999f, eps = 1e-5f;
};

struct AdamState {
  std::vector<float> m, v;  // first and second moments, one per parameter
  int64_t t = 0;            // steps taken
  void resize(std::size_t n) {
    m.assign(n, 0.0f);
    v.assign(n, 0.0f);
    t = 0;
  }
};

// below this many parameters the passes over the flat buffers (norm, Adam, the learner's gradient
// sum) run on one thread: a parallel region waits for its partner thread to wake, 0.7 ms and more
// when another process holds that core (issue 31), longer than a pass takes on one thread
// (79 k parameters, the default network: norm 0.03 ms, gradient sum 0.12 ms, Adam 0.2 ms)
inline constexpr std::size_t kParallelMinParams = std::size_t(1) << 18;

// sqrt(sum g^2), accumulated in double in a fixed order (the same bits on any number of threads)
double global_norm(const float* g, std::size_t n, int threads = 1);
// scales g so its global norm is at most max_norm (torch.nn.utils.clip_grad_norm_: factor
// max_norm / (norm + 1e-6), never above 1); returns the norm before clipping
double clip_global_norm(float* g, std::size_t n, double max_norm);
// the same with the norm already computed (global_norm(g, n)): the learner checks it first
void clip_to_norm(float* g, std::size_t n, double norm, double max_norm);
// one Adam step with learning rate lr (overrides cfg.lr, for schedules), on `threads` threads
// (elementwise: the same bits on any number)
void adam_step(const AdamConfig& cfg, AdamState& st, float* params, const float* g, std::size_t n, float lr,
               int threads = 1);

}  // namespace airlane::train
