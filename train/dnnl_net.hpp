// The network's forward and backward on oneDNN matmul primitives, one chunk of kChunk rows at a
// time, for one thread (the learner and the policy run one DnnlNet per thread inside their own
// OpenMP loops; oneDNN runs a primitive sequentially when called inside an active parallel region,
// so a chunk's result does not depend on the thread that computes it, and the learner's sums over
// shards (learner.hpp) give one exact result per seed, shard count and ISA). Primitives and buffers are made once;
// nothing allocates per call. fp32: fp32 everywhere. bf16: the matmul inputs (activations, weights, gradients of
// activations) are rounded to bf16, products accumulate in fp32, outputs, parameters and
// parameter gradients stay fp32 (the standard mixed-precision recipe); the two hidden layers'
// activations exist only in bf16 (their matmuls round them as they write them). The attention encoder
// (train/mlp.hpp) runs over Eigen in fp32 on the chunk, the trunk (fc1, fc2, heads) on oneDNN.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "train/mlp.hpp"

namespace airlane::train {

enum class Precision { kFp32, kBf16 };
// whether this CPU has native bf16 dot products (AVX512_BF16); oneDNN emulates them otherwise
bool cpu_has_bf16();
// whether oneDNN runs bf16 matmuls here at all (natively or emulated: AVX-512 at least; an AVX2
// CPU has none, and a bf16 DnnlNet there is refused with std::runtime_error)
bool bf16_runs();

// rows per DnnlNet call: activations of a chunk stay in L2
inline constexpr int kDnnlRows = 512;

class DnnlNet {
 public:
  DnnlNet(const NetShape& s, Precision p, int rows);
  ~DnnlNet();
  DnnlNet(DnnlNet&&) noexcept;
  DnnlNet& operator=(DnnlNet&&) noexcept;
  int rows() const;
  // the parameters the next calls use (train/mlp.hpp layout); bf16 rounds a copy of the weights,
  // or uses `rounded` (another net's rounded() of the same parameters, on the same thread: the
  // copy stays in that core's cache) when given
  void set_params(const float* params, const uint16_t* rounded = nullptr);
  const uint16_t* rounded() const;  // bf16: the rounded parameters in use (nullptr in fp32)
  // out (rows x 4, row-major) = network(x), x (n x inputs, row-major, n <= rows; rows beyond n
  // are computed on zeros and not written)
  void forward(const float* x, int n, float* out);
  // after forward on the same x: grad += d(loss)/d(params) for d_out (n x 4, row-major)
  void backward(const float* d_out, int n, float* grad);
  // the implementations oneDNN picked ("gemm:jit", ...), for the README and the bench
  std::string impl_info() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace airlane::train
