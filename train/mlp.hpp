// The paper's shared actor-critic (section 4), forward and backward written by hand over Eigen.
//   neighbour block (24) -> FC 32, ReLU            "encoder"
//   [ownship (6), encoded (32)] -> FC 256, ReLU    "fc1"
//   -> FC 256, ReLU                                "fc2"
//   -> policy logits (3), value (1)                "policy", "value"
// The attention encoder (Encoder::kAttention) replaces "encoder" by scaled dot-product attention of
// the ownship over its N neighbours (the authors' D2MAV-A idea): each neighbour's 8 features are
// embedded by one shared layer, h_j = relu(We x_j + be) ("attn.embed"); the ownship's query
// q = Wq own + bq ("attn.query"), keys k_j = Wk h_j, values v_j = Wv h_j ("attn.key", "attn.value",
// no bias), per head a_h = sum_j softmax_j(q_h . k_hj / sqrt(dk)) v_hj over the valid neighbours
// (a missing neighbour's block is all zeros; its separation feature, the block's second, is > 0
// for every real one), a = 0 when there is none; fc1 takes [own, a_1 .. a_heads]. Its weights do
// not depend on N. The keys and values are never formed (train/mlp.cpp: the products regrouped,
// 3.6x fewer multiply-adds at the default shape).
// Parameters live in one flat array (PyTorch nn.Linear layout: weight [out, in] row-major, then
// bias), so Adam, clipping, checkpoints and export all see one buffer. Batches are samples-as-rows:
// X is (B x 30) column-major, ownship features first. Templated on the scalar so a double path
// can check the float gradients by finite differences.
#pragma once
#include <Eigen/Dense>
#include <cstdint>
#include <string>
#include <vector>

#include "core/scenario.hpp"

namespace airlane::train {

enum class Encoder { kPaper, kAttention };
// "paper" | "attention"; throws core::InputError naming `field`
Encoder parse_encoder(const std::string& name, const std::string& field);
const char* encoder_name(Encoder e);

struct NetShape {
  static constexpr int kNbFeatures = 8;  // per neighbour (core::Sector::kNeighbourFeatures)
  Encoder encoder = Encoder::kPaper;
  int own = 6, nb = 24, enc = 32, hidden = 256, actions = 3;
  int heads = 2, head_dim = 16;  // attention only; enc is then the neighbour embedding's width
  core::Observation observation = core::Observation::kPaper;  // what the inputs mean (core/scenario.hpp)
  int inputs() const { return own + nb; }
  int outputs() const { return actions + 1; }  // logits, then the value
  int neighbours() const { return nb / kNbFeatures; }
  int encoded() const { return encoder == Encoder::kAttention ? heads * head_dim : enc; }  // fc1 takes own + this
  // the same parameters over the same kind of inputs (an attention network's do not depend on the
  // neighbour count)
  bool same_weights(const NetShape& o) const {
    return encoder == o.encoder && observation == o.observation && own == o.own && enc == o.enc && hidden == o.hidden &&
           actions == o.actions &&
           (encoder == Encoder::kAttention ? heads == o.heads && head_dim == o.head_dim : nb == o.nb);
  }
  std::string describe() const;  // "paper encoder, 6 + 24 inputs" / "attention encoder (2 x 16 heads), ..."
};

// where each tensor sits in the flat parameter array
struct ParamLayout {
  struct Tensor {
    std::string name;
    int rows, cols;  // [out, in] for weights, [out, 1] for biases
    std::size_t offset;
    std::size_t size() const { return std::size_t(rows) * cols; }
  };
  std::vector<Tensor> tensors;  // encoder.* (or attn.*), fc1.*, fc2.*, policy.*, value.*
  std::size_t total = 0;
  explicit ParamLayout(const NetShape& s);
  const Tensor& get(const std::string& name) const;
};

template <class S>
using MatX = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;  // column-major

// activations of one chunk of samples, preallocated for `rows` samples
template <class S>
using RowMatX = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// activations of one chunk of samples, preallocated for `rows` samples; e is the encoder's output
// (rows x encoded()); the attention buffers hold one row per (sample, neighbour), sample-major
template <class S>
struct Workspace {
  MatX<S> e, h1, h2, out, d_out, d_h2, d_h1, d_e;
  RowMatX<S> xn, hn, d_hn;                        // (rows N x 8), (rows N x enc)
  RowMatX<S> q, d_q;                              // (rows x heads dk): the queries
  RowMatX<S> g, u, d_g, d_u;                      // (rows x heads enc): per head Wk^T q, sum_j alpha_j h_j
  Eigen::Matrix<S, Eigen::Dynamic, 1> d_alpha;    // (rows N): one head's d loss / d alpha
  RowMatX<S> att, d_att;                          // (rows x heads dk): the attention's output and its gradient
  RowMatX<S> alpha, mask;                         // (rows N x heads) attention weights, (rows x N) 1 = valid
  std::vector<const S*> nb_row;                   // (N): one sample's valid neighbours' embeddings ...
  Eigen::Matrix<S, Eigen::Dynamic, 1> nb_weight;  // (N): ... and their weights in one head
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

// the attention encoder alone (s.encoder == kAttention): ws.att (rows x encoded(), row-major) =
// attention of the ownship over x's neighbours (x: rows x inputs, row-major, as oneDNN's trunk
// holds its chunk); and, after it on the same rows, grad += its parameters' gradients given
// d(loss)/d(e) in ws.d_att (oneDNN's trunk uses these: train/dnnl_net.hpp)
template <class S>
void attention_forward(const NetShape& s, const S* params, const Eigen::Ref<const RowMatX<S>>& x, Workspace<S>& ws,
                       int rows);
template <class S>
void attention_backward(const NetShape& s, const S* params, const Eigen::Ref<const RowMatX<S>>& x, Workspace<S>& ws,
                        int rows, S* grad);

}  // namespace airlane::train
