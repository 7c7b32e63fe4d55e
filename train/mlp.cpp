#include "train/mlp.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "core/error.hpp"
#include "core/rng.hpp"

namespace airlane::train {

Encoder parse_encoder(const std::string& name, const std::string& field) {
  if (name == "paper") return Encoder::kPaper;
  if (name == "attention") return Encoder::kAttention;
  throw core::InputError(field + ": expected paper or attention, got \"" + name + "\"");
}

const char* encoder_name(Encoder e) { return e == Encoder::kAttention ? "attention" : "paper"; }

std::string NetShape::describe() const {
  std::string d = std::string(encoder_name(encoder)) + " encoder";
  if (encoder == Encoder::kAttention) d += " (" + std::to_string(heads) + " x " + std::to_string(head_dim) + " heads)";
  return d + ", " + std::to_string(own) + " + " + std::to_string(nb) + " inputs (" +
         core::observation_name(observation) + " observation), encoder width " + std::to_string(enc) + ", hidden " +
         std::to_string(hidden);
}

ParamLayout::ParamLayout(const NetShape& s) {
  auto add = [&](const std::string& name, int rows, int cols) {
    tensors.push_back({name, rows, cols, total});
    total += std::size_t(rows) * cols;
  };
  if (s.encoder == Encoder::kAttention) {
    const int A = s.heads * s.head_dim;
    add("attn.embed.weight", s.enc, NetShape::kNbFeatures);
    add("attn.embed.bias", s.enc, 1);
    add("attn.query.weight", A, s.own);
    add("attn.query.bias", A, 1);
    add("attn.key.weight", A, s.enc);
    add("attn.value.weight", A, s.enc);
  } else {
    add("encoder.weight", s.enc, s.nb);
    add("encoder.bias", s.enc, 1);
  }
  add("fc1.weight", s.hidden, s.own + s.encoded());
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
  e.resize(rows, s.encoded());
  d_e.resize(rows, s.encoded());
  if (s.encoder == Encoder::kAttention) {
    const int RN = rows * s.neighbours(), A = s.heads * s.head_dim;
    xn.resize(RN, NetShape::kNbFeatures);
    hn.resize(RN, s.enc);
    d_hn.resize(RN, s.enc);
    q.resize(rows, A);
    d_q.resize(rows, A);
    g.resize(rows, s.heads * s.enc);
    u.resize(rows, s.heads * s.enc);
    d_g.resize(rows, s.heads * s.enc);
    d_u.resize(rows, s.heads * s.enc);
    d_alpha.resize(RN);
    att.resize(rows, A);
    d_att.resize(rows, A);
    alpha.resize(RN, s.heads);
    mask.resize(rows, s.neighbours());
    nb_row.resize(std::size_t(s.neighbours()));
    nb_weight.resize(s.neighbours());
  }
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
  std::size_t enc_w, enc_b, q_w, q_b, k_w, v_w, fc1_w, fc1_b, fc2_w, fc2_b, head_w, head_b;
  explicit Offsets(const NetShape& s) {
    enc_w = 0;
    if (s.encoder == Encoder::kAttention) {
      const std::size_t A = std::size_t(s.heads) * s.head_dim;
      enc_b = enc_w + std::size_t(s.enc) * NetShape::kNbFeatures;
      q_w = enc_b + s.enc;
      q_b = q_w + A * s.own;
      k_w = q_b + A;
      v_w = k_w + A * s.enc;
      fc1_w = v_w + A * s.enc;
    } else {
      enc_b = enc_w + std::size_t(s.enc) * s.nb;
      q_w = q_b = k_w = v_w = 0;
      fc1_w = enc_b + s.enc;
    }
    fc1_b = fc1_w + std::size_t(s.hidden) * (s.own + s.encoded());
    fc2_w = fc1_b + s.hidden;
    fc2_b = fc2_w + std::size_t(s.hidden) * s.hidden;
    head_w = fc2_b + s.hidden;
    head_b = head_w + std::size_t(s.outputs()) * s.hidden;
  }
};

// a . b over n, in 16 interleaved partial sums added pairwise: a fixed order (the same bits on any
// thread) that the compiler can vectorise, where one running sum forces n dependent scalar adds.
// The pairwise halving is written as whole-vector adds: the same additions, without the spills
// through the stack that the compiler made of the array form
template <class S>
[[gnu::always_inline]] inline S dot_product(const S* __restrict a, const S* __restrict b, int n) {
  constexpr int L = 16;
  using V16 [[gnu::vector_size(L * sizeof(S))]] = S;
  V16 acc = {};
  int c = 0;
  for (; c + L <= n; c += L) {
    V16 x, y;
    std::memcpy(&x, a + c, sizeof x);
    std::memcpy(&y, b + c, sizeof y);
    acc += x * y;
  }
  for (int k = 0; c < n; ++c, ++k) acc[k] += a[c] * b[c];
  auto h8 = __builtin_shufflevector(acc, acc, 0, 1, 2, 3, 4, 5, 6, 7) +
            __builtin_shufflevector(acc, acc, 8, 9, 10, 11, 12, 13, 14, 15);
  auto h4 = __builtin_shufflevector(h8, h8, 0, 1, 2, 3) + __builtin_shufflevector(h8, h8, 4, 5, 6, 7);
  auto h2 = __builtin_shufflevector(h4, h4, 0, 1) + __builtin_shufflevector(h4, h4, 2, 3);
  return h2[0] + h2[1];
}

// dst[c] = sum over the listed rows k (in order, from 0) of w[k] * rows[k][c], c < n: 16 columns at a
// time in registers, so each column's sums are the ones a plain dst[c] += w * row[c] sweep makes
template <class S>
[[gnu::always_inline]] inline void weighted_row_sum(S* __restrict dst, const S* const* rows, const S* w, int count,
                                                    int n) {
  constexpr int L = 16;
  int c = 0;
  for (; c + L <= n; c += L) {
    S acc[L] = {};
    for (int k = 0; k < count; ++k)
      for (int i = 0; i < L; ++i) acc[i] += w[k] * rows[k][c + i];
    for (int i = 0; i < L; ++i) dst[c + i] = acc[i];
  }
  for (; c < n; ++c) {
    S acc = 0;
    for (int k = 0; k < count; ++k) acc += w[k] * rows[k][c];
    dst[c] = acc;
  }
}

// the attention encoder's forward: ws.att (rows x heads dk) = attention of own over the neighbours.
// X: the inputs, rows x inputs, either layout (the trunk's row-major chunk, or Eigen's column-major
// batch). Keys and values are never formed: per head, q . (Wk h_j) = (Wk^T q) . h_j and
// sum_j alpha_j Wv h_j = Wv (sum_j alpha_j h_j), so each sample's query is taken into the embedding
// space once (g = Wk^T q) and its weighted embeddings u summed before one product with Wv. Per
// sample: 2 N heads enc (scores, weighted sums) + 2 heads dk enc (g, Wv u) multiply-adds, where
// keys and values cost 2 N heads dk enc (8 neighbours, 2 x 16 heads, enc 32: 3.1 k against 16.4 k)
template <class S, class X>
void attend_forward(const NetShape& s, const S* p, const Offsets& off, const X& x, Workspace<S>& ws, int rows) {
  const int N = s.neighbours(), F = NetShape::kNbFeatures, H = s.heads, dk = s.head_dim, A = H * dk, RN = rows * N,
            E = s.enc;
  RowMap<S> we(p + off.enc_w, E, F), wq(p + off.q_w, A, s.own), wk(p + off.k_w, A, E), wv(p + off.v_w, A, E);
  VecMap<S> be(p + off.enc_b, E), bq(p + off.q_b, A);
  // one row per (sample, neighbour); valid = the separation feature is set
  for (int r = 0; r < rows; ++r) {
    if constexpr (X::IsRowMajor) {  // a sample's neighbours are contiguous in both
      std::memcpy(ws.xn.data() + std::size_t(r) * N * F, x.data() + std::size_t(r) * x.outerStride() + s.own,
                  sizeof(S) * std::size_t(N) * F);
    } else {
      for (int j = 0; j < N; ++j)
        for (int f = 0; f < F; ++f) ws.xn(r * N + j, f) = x(r, s.own + F * j + f);
    }
    for (int j = 0; j < N; ++j) ws.mask(r, j) = x(r, s.own + F * j + 1) > S(0) ? S(1) : S(0);
  }
  auto xn = ws.xn.topRows(RN);
  auto hn = ws.hn.topRows(RN);
  hn.noalias() = xn * we.transpose();
  hn.rowwise() += be;
  hn = hn.cwiseMax(S(0));
  auto q = ws.q.topRows(rows);
  q.noalias() = x.topLeftCorner(rows, s.own) * wq.transpose();
  q.rowwise() += bq;
  for (int h = 0; h < H; ++h)
    ws.g.block(0, h * E, rows, E).noalias() = q.middleCols(h * dk, dk) * wk.middleRows(h * dk, dk);
  const S scale = S(1) / std::sqrt(S(dk));
  const std::size_t HE = std::size_t(H) * E;
  S* weight = ws.nb_weight.data();
  const S** row = ws.nb_row.data();
  for (int r = 0; r < rows; ++r) {
    for (int h = 0; h < H; ++h) {
      const S* gh = ws.g.data() + std::size_t(r) * HE + std::size_t(h) * E;
      S top = -std::numeric_limits<S>::infinity();
      for (int j = 0; j < N; ++j) {
        S sc = 0;
        if (ws.mask(r, j) != S(0)) {
          sc = dot_product(gh, ws.hn.data() + std::size_t(r * N + j) * E, E) * scale;
          top = std::max(top, sc);
        }
        ws.alpha(r * N + j, h) = sc;
      }
      S sum = 0;
      for (int j = 0; j < N; ++j) {
        S w = ws.mask(r, j) != S(0) ? std::exp(ws.alpha(r * N + j, h) - top) : S(0);
        ws.alpha(r * N + j, h) = w;
        sum += w;
      }
      S* uh = ws.u.data() + std::size_t(r) * HE + std::size_t(h) * E;
      if (sum == S(0)) {  // no neighbour: u = 0, so a = 0
        for (int c = 0; c < E; ++c) uh[c] = S(0);
        continue;
      }
      int count = 0;
      for (int j = 0; j < N; ++j) {
        S w = ws.alpha(r * N + j, h) / sum;
        ws.alpha(r * N + j, h) = w;
        if (ws.mask(r, j) == S(0)) continue;
        weight[count] = w;
        row[count++] = ws.hn.data() + std::size_t(r * N + j) * E;
      }
      weighted_row_sum(uh, row, weight, count, E);
    }
  }
  for (int h = 0; h < H; ++h)
    ws.att.block(0, h * dk, rows, dk).noalias() = ws.u.block(0, h * E, rows, E) * wv.middleRows(h * dk, dk).transpose();
}

// its backward: parameter gradients from ws.d_att (d loss / d a)
template <class S, class X>
void attend_backward(const NetShape& s, const S* p, const Offsets& off, const X& x, Workspace<S>& ws, int rows, S* g) {
  const int N = s.neighbours(), F = NetShape::kNbFeatures, H = s.heads, dk = s.head_dim, A = H * dk, RN = rows * N,
            E = s.enc;
  RowMap<S> wk(p + off.k_w, A, E), wv(p + off.v_w, A, E);
  RowMapMut<S> gwe(g + off.enc_w, E, F), gwq(g + off.q_w, A, s.own), gwk(g + off.k_w, A, E), gwv(g + off.v_w, A, E);
  VecMapMut<S> gbe(g + off.enc_b, E), gbq(g + off.q_b, A);
  const S scale = S(1) / std::sqrt(S(dk));
  const std::size_t HE = std::size_t(H) * E;
  S* weight = ws.nb_weight.data();
  const S** row = ws.nb_row.data();
  // a = Wv u: Wv's gradient and d u
  for (int h = 0; h < H; ++h) {
    auto d_ah = ws.d_att.block(0, h * dk, rows, dk);
    gwv.middleRows(h * dk, dk).noalias() += d_ah.transpose() * ws.u.block(0, h * E, rows, E);
    ws.d_u.block(0, h * E, rows, E).noalias() = d_ah * wv.middleRows(h * dk, dk);
  }
  // through the softmax: d alpha_j = du . h_j; d score_j = alpha_j (d alpha_j - sum_i alpha_i d alpha_i);
  // d h_j = alpha_j du + scale d score_j g, d g = scale sum_j d score_j h_j
  for (int r = 0; r < rows; ++r) {
    for (int j = 0; j < N; ++j) {
      S* dhj = ws.d_hn.data() + std::size_t(r * N + j) * E;
      for (int c = 0; c < E; ++c) dhj[c] = S(0);
    }
    for (int h = 0; h < H; ++h) {
      const S* duh = ws.d_u.data() + std::size_t(r) * HE + std::size_t(h) * E;
      const S* gh = ws.g.data() + std::size_t(r) * HE + std::size_t(h) * E;
      S* dgh = ws.d_g.data() + std::size_t(r) * HE + std::size_t(h) * E;
      S dot = 0;
      for (int j = 0; j < N; ++j) {
        S da = 0;
        if (ws.mask(r, j) != S(0)) da = dot_product(duh, ws.hn.data() + std::size_t(r * N + j) * E, E);
        ws.d_alpha(r * N + j) = da;
        dot += ws.alpha(r * N + j, h) * da;
      }
      int count = 0;
      for (int j = 0; j < N; ++j) {
        if (ws.mask(r, j) == S(0)) continue;
        const S w = ws.alpha(r * N + j, h), ds = w * (ws.d_alpha(r * N + j) - dot) * scale;
        const S* hj = ws.hn.data() + std::size_t(r * N + j) * E;
        S* __restrict dhj = ws.d_hn.data() + std::size_t(r * N + j) * E;
        for (int c = 0; c < E; ++c) dhj[c] += w * duh[c] + ds * gh[c];
        weight[count] = ds;
        row[count++] = hj;
      }
      weighted_row_sum(dgh, row, weight, count, E);
    }
    // through the embedding's ReLU, while the sample's rows are in cache
    for (int j = 0; j < N; ++j) {
      const S* __restrict hj = ws.hn.data() + std::size_t(r * N + j) * E;
      S* __restrict dhj = ws.d_hn.data() + std::size_t(r * N + j) * E;
      for (int c = 0; c < E; ++c) dhj[c] = hj[c] > S(0) ? dhj[c] : S(0);
    }
  }
  // g = Wk^T q per head: Wk's gradient and d q
  auto d_q = ws.d_q.topRows(rows);
  auto q = ws.q.topRows(rows);
  for (int h = 0; h < H; ++h) {
    auto d_gh = ws.d_g.block(0, h * E, rows, E);
    gwk.middleRows(h * dk, dk).noalias() += q.middleCols(h * dk, dk).transpose() * d_gh;
    d_q.middleCols(h * dk, dk).noalias() = d_gh * wk.middleRows(h * dk, dk).transpose();
  }
  gwq.noalias() += d_q.transpose() * x.topLeftCorner(rows, s.own);
  // bias sums as plain loops: Eigen's vectorised colwise().sum() of a row-major block into a Map
  // peels by the destination's alignment, so the rounding would depend on where grad lies
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < A; ++c) gbq[c] += ws.d_q(r, c);
  gwe.noalias() += ws.d_hn.topRows(RN).transpose() * ws.xn.topRows(RN);
  // each column summed over the rows in order, 16 columns at a time in registers
  constexpr int L = 16;
  for (int c0 = 0; c0 < E; c0 += L) {
    const int w = std::min(L, E - c0);
    S acc[L] = {};
    const S* __restrict col = ws.d_hn.data() + c0;
    if (w == L) {
      for (int r = 0; r < RN; ++r)
        for (int i = 0; i < L; ++i) acc[i] += col[std::size_t(r) * E + i];
    } else {
      for (int r = 0; r < RN; ++r)
        for (int i = 0; i < w; ++i) acc[i] += col[std::size_t(r) * E + i];
    }
    for (int i = 0; i < w; ++i) gbe[c0 + i] += acc[i];
  }
}

}  // namespace

template <class S>
void forward(const NetShape& s, const S* p, const Eigen::Ref<const MatX<S>>& x, Workspace<S>& ws, int rows) {
  Offsets off(s);
  const int E = s.encoded();
  RowMap<S> w1(p + off.fc1_w, s.hidden, s.own + E), w2(p + off.fc2_w, s.hidden, s.hidden),
      wh(p + off.head_w, s.outputs(), s.hidden);
  VecMap<S> b1(p + off.fc1_b, s.hidden), b2(p + off.fc2_b, s.hidden), bh(p + off.head_b, s.outputs());
  auto own = x.topLeftCorner(rows, s.own);
  auto e = ws.e.topRows(rows);
  auto h1 = ws.h1.topRows(rows);
  auto h2 = ws.h2.topRows(rows);
  auto out = ws.out.topRows(rows);
  if (s.encoder == Encoder::kAttention) {
    attend_forward(s, p, off, x, ws, rows);
    e = ws.att.topRows(rows);
  } else {
    // encoder: relu(nb We^T + be)
    RowMap<S> we(p + off.enc_w, s.enc, s.nb);
    VecMap<S> be(p + off.enc_b, s.enc);
    e.noalias() = x.block(0, s.own, rows, s.nb) * we.transpose();
    e.rowwise() += be;
    e = e.cwiseMax(S(0));
  }
  // fc1 on [own, e] without building the concatenation
  h1.noalias() = own * w1.leftCols(s.own).transpose();
  h1.noalias() += e * w1.rightCols(E).transpose();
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
  const int E = s.encoded();
  RowMap<S> w1(p + off.fc1_w, s.hidden, s.own + E), w2(p + off.fc2_w, s.hidden, s.hidden),
      wh(p + off.head_w, s.outputs(), s.hidden);
  RowMapMut<S> gw1(g + off.fc1_w, s.hidden, s.own + E), gw2(g + off.fc2_w, s.hidden, s.hidden),
      gwh(g + off.head_w, s.outputs(), s.hidden);
  VecMapMut<S> gb1(g + off.fc1_b, s.hidden), gb2(g + off.fc2_b, s.hidden), gbh(g + off.head_b, s.outputs());
  auto own = x.topLeftCorner(rows, s.own);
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
  gw1.rightCols(E).noalias() += d_h1.transpose() * e;
  gb1 += d_h1.colwise().sum();
  // encoder
  d_e.noalias() = d_h1 * w1.rightCols(E);
  if (s.encoder == Encoder::kAttention) {
    ws.d_att.topRows(rows) = d_e;
    attend_backward(s, p, off, x, ws, rows, g);
    return;
  }
  RowMapMut<S> gwe(g + off.enc_w, s.enc, s.nb);
  VecMapMut<S> gbe(g + off.enc_b, s.enc);
  d_e = (e.array() > S(0)).select(d_e, S(0));
  gwe.noalias() += d_e.transpose() * x.block(0, s.own, rows, s.nb);
  gbe += d_e.colwise().sum();
}

template <class S>
void attention_forward(const NetShape& s, const S* p, const Eigen::Ref<const RowMatX<S>>& x, Workspace<S>& ws,
                       int rows) {
  attend_forward(s, p, Offsets(s), x, ws, rows);
}

template <class S>
void attention_backward(const NetShape& s, const S* p, const Eigen::Ref<const RowMatX<S>>& x, Workspace<S>& ws,
                        int rows, S* g) {
  attend_backward(s, p, Offsets(s), x, ws, rows, g);
}

template void attention_forward<float>(const NetShape&, const float*, const Eigen::Ref<const RowMatX<float>>&,
                                       Workspace<float>&, int);
template void attention_backward<float>(const NetShape&, const float*, const Eigen::Ref<const RowMatX<float>>&,
                                        Workspace<float>&, int, float*);
template struct Workspace<float>;
template struct Workspace<double>;
template void forward<float>(const NetShape&, const float*, const Eigen::Ref<const MatX<float>>&, Workspace<float>&,
                             int);
template void forward<double>(const NetShape&, const double*, const Eigen::Ref<const MatX<double>>&, Workspace<double>&,
                              int);
template void backward<float>(const NetShape&, const float*, const Eigen::Ref<const MatX<float>>&, Workspace<float>&,
                              int, float*);
template void backward<double>(const NetShape&, const double*, const Eigen::Ref<const MatX<double>>&,
                               Workspace<double>&, int, double*);

}  // namespace airlane::train
