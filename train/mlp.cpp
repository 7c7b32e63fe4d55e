#include "train/mlp.hpp"

#include <cmath>
#include <stdexcept>

#include "core/rng.hpp"

namespace airlane::train {

ParamLayout::ParamLayout(const NetShape& s) {
  auto add = [&](const std::string& name, int rows, int cols) {
    tensors.push_back({name, rows, cols, total});
    total += std::size_t(rows) * cols;
  };
  add("encoder.weight", s.enc, s.nb);
  add("encoder.bias", s.enc, 1);
  add("fc1.weight", s.hidden, s.own + s.enc);
  add("fc1.bias", s.hidden, 1);
  add("fc2.weight", s.hidden, s.hidden);
  add("fc2.bias", s.hidden, 1);
  // policy and value weights adjacent: one (4 x 256) head product; biases adjacent too
  add("policy.weight", s.actions, s.hidden);
  add("value.weight", 1, s.hidden);
  add("policy.bias", s.actions, 1);
  add("value.bias", 1, 1);
}

const ParamLayout::Tensor& ParamLayout::get(const std::string& name) const {
  for (const auto& t : tensors)
    if (t.name == name) return t;
  throw std::out_of_range("no tensor " + name);
}

template <class S>
void Workspace<S>::resize(const NetShape& s, int rows) {
  e.resize(rows, s.enc);
  d_e.resize(rows, s.enc);
  h1.resize(rows, s.hidden);
  d_h1.resize(rows, s.hidden);
  h2.resize(rows, s.hidden);
  d_h2.resize(rows, s.hidden);
  out.resize(rows, s.outputs());
  d_out.resize(rows, s.outputs());
}

void init_params(const NetShape& s, float* params, uint64_t seed) {
  ParamLayout layout(s);
  for (std::size_t k = 0; k < layout.tensors.size(); ++k) {
    const auto& t = layout.tensors[k];
    bool bias = t.cols == 1;
    // the policy head starts 100x smaller (near-uniform actions, as CleanRL's 0.01 gain)
    double gain = t.name == "policy.weight" ? 0.01 : 1.0;
    double limit = gain * std::sqrt(6.0 / double(t.rows + t.cols));
    for (std::size_t i = 0; i < t.size(); ++i) {
      double u = core::draw_uniform({seed, core::Stream::kWeightInit}, 0, uint32_t(k), i);
      params[t.offset + i] = bias ? 0.0f : float((2.0 * u - 1.0) * limit);
    }
  }
}

namespace {

template <class S>
using RowMap = Eigen::Map<const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;
template <class S>
using RowMapMut = Eigen::Map<Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;
template <class S>
using VecMap = Eigen::Map<const Eigen::Matrix<S, 1, Eigen::Dynamic>>;
template <class S>
using VecMapMut = Eigen::Map<Eigen::Matrix<S, 1, Eigen::Dynamic>>;

// the offsets of ParamLayout by arithmetic (no allocation on the hot path; a test checks both agree)
struct Offsets {
  std::size_t enc_w, enc_b, fc1_w, fc1_b, fc2_w, fc2_b, head_w, head_b;
  explicit Offsets(const NetShape& s) {
    enc_w = 0;
    enc_b = enc_w + std::size_t(s.enc) * s.nb;
    fc1_w = enc_b + s.enc;
    fc1_b = fc1_w + std::size_t(s.hidden) * (s.own + s.enc);
    fc2_w = fc1_b + s.hidden;
    fc2_b = fc2_w + std::size_t(s.hidden) * s.hidden;
    head_w = fc2_b + s.hidden;
    head_b = head_w + std::size_t(s.outputs()) * s.hidden;
  }
};

}  // namespace

template <class S>
void forward(const NetShape& s, const S* p, const Eigen::Ref<const MatX<S>>& x, Workspace<S>& ws, int rows) {
  Offsets off(s);
  RowMap<S> we(p + off.enc_w, s.enc, s.nb), w1(p + off.fc1_w, s.hidden, s.own + s.enc),
      w2(p + off.fc2_w, s.hidden, s.hidden), wh(p + off.head_w, s.outputs(), s.hidden);
  VecMap<S> be(p + off.enc_b, s.enc), b1(p + off.fc1_b, s.hidden), b2(p + off.fc2_b, s.hidden),
      bh(p + off.head_b, s.outputs());
  auto own = x.topLeftCorner(rows, s.own);
  auto nb = x.block(0, s.own, rows, s.nb);
  auto e = ws.e.topRows(rows);
  auto h1 = ws.h1.topRows(rows);
  auto h2 = ws.h2.topRows(rows);
  auto out = ws.out.topRows(rows);
  // encoder: relu(nb We^T + be)
  e.noalias() = nb * we.transpose();
  e.rowwise() += be;
  e = e.cwiseMax(S(0));
  // fc1 on [own, e] without building the concatenation
  h1.noalias() = own * w1.leftCols(s.own).transpose();
  h1.noalias() += e * w1.rightCols(s.enc).transpose();
  h1.rowwise() += b1;
  h1 = h1.cwiseMax(S(0));
  h2.noalias() = h1 * w2.transpose();
  h2.rowwise() += b2;
  h2 = h2.cwiseMax(S(0));
  // heads: 3 logits and the value in one product
  out.noalias() = h2 * wh.transpose();
  out.rowwise() += bh;
}

template <class S>
void backward(const NetShape& s, const S* p, const Eigen::Ref<const MatX<S>>& x, Workspace<S>& ws, int rows, S* g) {
  Offsets off(s);
  RowMap<S> w1(p + off.fc1_w, s.hidden, s.own + s.enc), w2(p + off.fc2_w, s.hidden, s.hidden),
      wh(p + off.head_w, s.outputs(), s.hidden);
  RowMapMut<S> gwe(g + off.enc_w, s.enc, s.nb), gw1(g + off.fc1_w, s.hidden, s.own + s.enc),
      gw2(g + off.fc2_w, s.hidden, s.hidden), gwh(g + off.head_w, s.outputs(), s.hidden);
  VecMapMut<S> gbe(g + off.enc_b, s.enc), gb1(g + off.fc1_b, s.hidden), gb2(g + off.fc2_b, s.hidden),
      gbh(g + off.head_b, s.outputs());
  auto own = x.topLeftCorner(rows, s.own);
  auto nb = x.block(0, s.own, rows, s.nb);
  auto e = ws.e.topRows(rows);
  auto h1 = ws.h1.topRows(rows);
  auto h2 = ws.h2.topRows(rows);
  auto d_out = ws.d_out.topRows(rows);
  auto d_h2 = ws.d_h2.topRows(rows);
  auto d_h1 = ws.d_h1.topRows(rows);
  auto d_e = ws.d_e.topRows(rows);
  // heads
  gwh.noalias() += d_out.transpose() * h2;
  gbh += d_out.colwise().sum();
  // fc2 (ReLU gate: the activation is > 0 exactly where the pre-activation was)
  d_h2.noalias() = d_out * wh;
  d_h2 = (h2.array() > S(0)).select(d_h2, S(0));
  gw2.noalias() += d_h2.transpose() * h1;
  gb2 += d_h2.colwise().sum();
  // fc1
  d_h1.noalias() = d_h2 * w2;
  d_h1 = (h1.array() > S(0)).select(d_h1, S(0));
  gw1.leftCols(s.own).noalias() += d_h1.transpose() * own;
  gw1.rightCols(s.enc).noalias() += d_h1.transpose() * e;
  gb1 += d_h1.colwise().sum();
  // encoder
  d_e.noalias() = d_h1 * w1.rightCols(s.enc);
  d_e = (e.array() > S(0)).select(d_e, S(0));
  gwe.noalias() += d_e.transpose() * nb;
  gbe += d_e.colwise().sum();
}

template struct Workspace<float>;
template struct Workspace<double>;
template void forward<float>(const NetShape&, const float*, const Eigen::Ref<const MatX<float>>&, Workspace<float>&, int);
template void forward<double>(const NetShape&, const double*, const Eigen::Ref<const MatX<double>>&, Workspace<double>&, int);
template void backward<float>(const NetShape&, const float*, const Eigen::Ref<const MatX<float>>&, Workspace<float>&, int, float*);
template void backward<double>(const NetShape&, const double*, const Eigen::Ref<const MatX<double>>&, Workspace<double>&, int, double*);

}  // namespace airlane::train
