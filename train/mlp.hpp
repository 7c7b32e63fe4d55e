// The paper's shared actor-critic (section 4), forward and backward written by hand over Eigen.
//   neighbour block (24) -> FC 32, ReLU            "encoder"
//   [ownship (6), encoded (32)] -> FC 256, ReLU    "fc1"
//   -> FC 256, ReLU                                "fc2"
//   -> policy logits (3), value (1)                "policy", "value"
// Parameters live in one flat array (PyTorch nn.Linear layout: weight [out, in] row-major, then
// bias), so Adam, clipping, checkpoints and export all see one buffer. Batches are samples-as-rows:
// X is (B x 30) column-major, ownship features first. Templated on the scalar so a double path
// can check the float gradients by finite differences.
#pragma once
#include <Eigen/Dense>
#include <cstdint>
#include <string>
#include <vector>

namespace airlane::train {

struct NetShape {
  int own = 6, nb = 24, enc = 32, hidden = 256, actions = 3;
  int inputs() const { return own + nb; }
  int outputs() const { return actions + 1; }  // logits, then the value
};

// where each tensor sits in the flat parameter array
struct ParamLayout {
  struct Tensor {
    std::string name;
    int rows, cols;  // [out, in] for weights, [out, 1] for biases
    std::size_t offset;
    std::size_t size() const { return std::size_t(rows) * cols; }
  };
  std::vector<Tensor> tensors;  // encoder.weight, encoder.bias, fc1.*, fc2.*, policy.*, value.*
  std::size_t total = 0;
  explicit ParamLayout(const NetShape& s);
  const Tensor& get(const std::string& name) const;
};

template <class S>
using MatX = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;  // column-major

// activations of one chunk of samples, preallocated for `rows` samples
template <class S>
struct Workspace {
  MatX<S> e, h1, h2, out, d_out, d_h2, d_h1, d_e;
  void resize(const NetShape& s, int rows);
  int rows() const { return int(out.rows()); }
};

// Glorot-uniform weights (as Keras, the authors' framework), zero biases; seeded, counter-based
void init_params(const NetShape& s, float* params, uint64_t seed);

// out (B x 4) = network(X); X has B rows; ws sized for at least B rows
template <class S>
void forward(const NetShape& s, const S* params, const Eigen::Ref<const MatX<S>>& x, Workspace<S>& ws, int rows);

// grad += d(loss)/d(params), given d(loss)/d(out) in ws.d_out, after forward on the same rows
template <class S>
void backward(const NetShape& s, const S* params, const Eigen::Ref<const MatX<S>>& x, Workspace<S>& ws, int rows,
              S* grad);

}  // namespace airlane::train
