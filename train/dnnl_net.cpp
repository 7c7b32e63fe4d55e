#include "train/dnnl_net.hpp"

#include <fmt/format.h>

#include <cstring>
#include <oneapi/dnnl/dnnl.hpp>
#include <stdexcept>
#include <unordered_map>

#include "core/error.hpp"
#include "core/signals.hpp"

namespace airlane::train {

bool cpu_has_bf16() { return dnnl::get_effective_cpu_isa() >= dnnl::cpu_isa::avx512_core_bf16; }

namespace {

using dnnl::memory;
using dt = memory::data_type;

const dnnl::engine& cpu_engine() {
  static const dnnl::engine eng(dnnl::engine::kind::cpu, 0);
  return eng;
}

}  // namespace

bool bf16_runs() {
  // asked of oneDNN itself: can it make a bf16 matmul on this CPU
  static const bool ok = [] {
    try {
      memory::desc a({16, 16}, dt::bf16, memory::format_tag::ab), c({16, 16}, dt::f32, memory::format_tag::ab);
      dnnl::matmul::primitive_desc pd(dnnl::matmul::desc(a, a, c), cpu_engine());
      return true;
    } catch (const dnnl::error&) {
      return false;
    }
  }();
  return ok;
}

namespace {

// fp32 -> bf16, round to nearest even (the values are finite: checked before they get here)
inline uint16_t to_bf16(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return uint16_t((u + 0x7FFFu + ((u >> 16) & 1u)) >> 16);
}
void to_bf16(const float* src, uint16_t* dst, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) dst[i] = to_bf16(src[i]);
}

// one matmul dst (M x N) = src (M x K) . wei (K x N) [+ bias] [relu] [+= dst]; operands are views
// with strides, their data pointers set per call; dst is fp32 unless `out` says bf16 (rounded to
// nearest even, as to_bf16)
struct Mm {
  dnnl::matmul prim;
  memory src, wei, bias, dst, scratch;
  std::unordered_map<int, memory> args;
  std::string impl;

  Mm() = default;
  Mm(memory::dim m, memory::dim k, memory::dim n, memory::dims src_strides, memory::dims wei_strides, dt in,
     bool with_bias, bool relu, bool accumulate, std::vector<uint8_t>& scratchpad, dt out = dt::f32) {
    const auto& eng = cpu_engine();
    memory::desc src_md({m, k}, in, src_strides), wei_md({k, n}, in, wei_strides), dst_md({m, n}, out, {n, 1}),
        bias_md({1, n}, dt::f32, {n, 1});
    dnnl::post_ops po;
    if (accumulate) po.append_sum(1.0f);
    if (relu) po.append_eltwise(1.0f, dnnl::algorithm::eltwise_relu, 0.0f, 0.0f);
    dnnl::primitive_attr attr;
    attr.set_post_ops(po);
    attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);
    dnnl::matmul::desc d =
        with_bias ? dnnl::matmul::desc(src_md, wei_md, bias_md, dst_md) : dnnl::matmul::desc(src_md, wei_md, dst_md);
    dnnl::matmul::primitive_desc pd(d, attr, eng);
    prim = dnnl::matmul(pd);
    impl = pd.impl_info_str();
    src = memory(src_md, eng, DNNL_MEMORY_NONE);
    wei = memory(wei_md, eng, DNNL_MEMORY_NONE);
    dst = memory(dst_md, eng, DNNL_MEMORY_NONE);
    args = {{DNNL_ARG_SRC, src}, {DNNL_ARG_WEIGHTS, wei}, {DNNL_ARG_DST, dst}};
    if (with_bias) {
      bias = memory(bias_md, eng, DNNL_MEMORY_NONE);
      args[DNNL_ARG_BIAS] = bias;
    }
    memory::desc sp = pd.scratchpad_desc();
    if (sp.get_size() > scratchpad.size()) scratchpad.resize(sp.get_size());
    scratch = memory(sp, eng, DNNL_MEMORY_NONE);
    args[DNNL_ARG_SCRATCHPAD] = scratch;
  }
  void run(dnnl::stream& s, const void* x, const void* w, const float* b, void* y, void* sp) {
    src.set_data_handle(const_cast<void*>(x));
    wei.set_data_handle(const_cast<void*>(w));
    if (b) bias.set_data_handle(const_cast<float*>(b));
    dst.set_data_handle(y);
    scratch.set_data_handle(sp);
    prim.execute(s, args);
  }
};

// a float buffer and, in bf16 mode, its bf16 copy: what a matmul reads
struct Act {
  std::vector<float> f;
  std::vector<uint16_t> b;
  void resize(std::size_t n, bool bf16, bool with_f32 = true) {
    if (with_f32) f.assign(n, 0.0f);
    if (bf16) b.assign(n, 0);
  }
  const void* mm(bool bf16) {  // the matmul operand, rounded to bf16 when asked
    if (!bf16) return f.data();
    to_bf16(f.data(), b.data(), f.size());
    return b.data();
  }
  const void* last(bool bf16) const { return bf16 ? static_cast<const void*>(b.data()) : f.data(); }  // as mm() left it
};

}  // namespace

struct DnnlNet::Impl {
  NetShape s;
  bool bf16;
  bool attention;  // the encoder runs over Eigen in fp32 (train/mlp.hpp), the trunk here
  int M;
  dnnl::stream stream;
  std::vector<uint8_t> scratchpad;
  // parameter offsets (train/mlp.hpp layout)
  std::size_t enc_w, enc_b, fc1_w, fc1_b, fc2_w, fc2_b, head_w, head_b;
  const float* p = nullptr;
  std::vector<uint16_t> pb;          // bf16 copy of the parameters
  const uint16_t* pbp = nullptr;     // the bf16 parameters in use: pb, or another net's (set_params)
  Act x, z, d_out, d_h2, d_h1, d_e;  // matmul inputs (with bf16 copies in bf16 mode)
  Act h1, h2;                        // hidden activations: in bf16 mode the matmuls write only their bf16 copies
  std::vector<float> e, out, d_z;    // only ever matmul outputs: fp32
  Workspace<float> aws;              // attention: its activations

  Mm f_enc, f_fc1, f_fc2, f_head, g_head, b_h2, g_fc2, b_h1, g_fc1, b_z, g_enc;

  Impl(const NetShape& shape, Precision prec, int rows)
      : s(shape),
        bf16(prec == Precision::kBf16),
        attention(shape.encoder == Encoder::kAttention),
        M(rows),
        stream(cpu_engine()) {
    ParamLayout L(s);
    enc_w = L.get(attention ? "attn.embed.weight" : "encoder.weight").offset;
    enc_b = L.get(attention ? "attn.embed.bias" : "encoder.bias").offset;
    fc1_w = L.get("fc1.weight").offset, fc1_b = L.get("fc1.bias").offset;
    fc2_w = L.get("fc2.weight").offset, fc2_b = L.get("fc2.bias").offset;
    head_w = L.get("policy.weight").offset, head_b = L.get("policy.bias").offset;  // policy then value: one head
    const memory::dim I = s.inputs(), NB = s.nb, EN = s.encoded(), Z = s.own + s.encoded(), H = s.hidden,
                      O = s.outputs(), m = M;
    if (attention) {
      aws.resize(s, int(m));
    }
    x.resize(std::size_t(m) * I, bf16);
    e.assign(std::size_t(m) * EN, 0.0f);
    z.resize(std::size_t(m) * Z, bf16);
    h1.resize(std::size_t(m) * H, bf16, !bf16);
    h2.resize(std::size_t(m) * H, bf16, !bf16);
    d_out.resize(std::size_t(m) * O, bf16);
    d_h2.resize(std::size_t(m) * H, bf16);
    d_h1.resize(std::size_t(m) * H, bf16);
    d_e.resize(std::size_t(m) * EN, bf16);
    out.assign(std::size_t(m) * O, 0.0f);
    d_z.assign(std::size_t(m) * Z, 0.0f);
    if (bf16) pb.assign(ParamLayout(s).total, 0);
    const dt in = bf16 ? dt::bf16 : dt::f32;
    auto& sp = scratchpad;
    // forward: weights [out, in] row-major are (in x out) views with strides {1, in}
    if (!attention) f_enc = Mm(m, NB, EN, {I, 1}, {1, NB}, in, true, true, false, sp);
    f_fc1 = Mm(m, Z, H, {Z, 1}, {1, Z}, in, true, true, false, sp, in);
    f_fc2 = Mm(m, H, H, {H, 1}, {1, H}, in, true, true, false, sp, in);
    f_head = Mm(m, H, O, {H, 1}, {1, H}, in, true, false, false, sp);
    // backward: parameter gradients accumulate (sum post-op); activation gradients overwrite
    g_head = Mm(O, m, H, {1, O}, {H, 1}, in, false, false, true, sp);
    b_h2 = Mm(m, O, H, {O, 1}, {H, 1}, in, false, false, false, sp);
    g_fc2 = Mm(H, m, H, {1, H}, {H, 1}, in, false, false, true, sp);
    b_h1 = Mm(m, H, H, {H, 1}, {H, 1}, in, false, false, false, sp);
    g_fc1 = Mm(H, m, Z, {1, H}, {Z, 1}, in, false, false, true, sp);
    b_z = Mm(m, H, Z, {H, 1}, {Z, 1}, in, false, false, false, sp);
    if (!attention) g_enc = Mm(EN, m, NB, {1, EN}, {I, 1}, in, false, false, true, sp);
  }

  void* hidden(Act& h) { return bf16 ? static_cast<void*>(h.b.data()) : h.f.data(); }
  const void* w(std::size_t off) const { return bf16 ? static_cast<const void*>(pbp + off) : p + off; }
  // x + column offset, in the matmul's element type (the neighbour block starts at column own)
  const void* x_at(const void* base, std::size_t col) const {
    return bf16 ? static_cast<const void*>(static_cast<const uint16_t*>(base) + col)
                : static_cast<const float*>(base) + col;
  }

  // the chunk's inputs as Eigen sees them (row-major, M x inputs)
  Eigen::Map<const RowMatX<float>> chunk() const { return {x.f.data(), M, s.inputs()}; }

  void forward(const float* xin, int n, float* y) {
    const int I = s.inputs(), EN = s.encoded(), Z = s.own + EN, O = s.outputs();
    std::memcpy(x.f.data(), xin, sizeof(float) * std::size_t(n) * I);
    std::fill(x.f.begin() + std::size_t(n) * I, x.f.end(), 0.0f);  // padding rows: zeros
    void* sp = scratchpad.data();
    if (attention) {  // padding rows see no neighbour: e = 0 there
      attention_forward<float>(s, p, chunk(), aws, M);
      std::memcpy(e.data(), aws.att.data(), sizeof(float) * std::size_t(M) * EN);
    } else {
      f_enc.run(stream, x_at(x.mm(bf16), s.own), w(enc_w), p + enc_b, e.data(), sp);
    }
    // z = [own, e]: fc1 sees the concatenation
    for (int r = 0; r < M; ++r) {
      std::memcpy(z.f.data() + std::size_t(r) * Z, x.f.data() + std::size_t(r) * I, sizeof(float) * s.own);
      std::memcpy(z.f.data() + std::size_t(r) * Z + s.own, e.data() + std::size_t(r) * EN, sizeof(float) * EN);
    }
    f_fc1.run(stream, z.mm(bf16), w(fc1_w), p + fc1_b, hidden(h1), sp);
    f_fc2.run(stream, h1.last(bf16), w(fc2_w), p + fc2_b, hidden(h2), sp);
    f_head.run(stream, h2.last(bf16), w(head_w), p + head_b, out.data(), sp);
    std::memcpy(y, out.data(), sizeof(float) * std::size_t(n) * O);
  }

  void backward(const float* dy, int n, float* g) {
    const int EN = s.encoded(), Z = s.own + EN, H = s.hidden, O = s.outputs();
    std::memcpy(d_out.f.data(), dy, sizeof(float) * std::size_t(n) * O);
    std::fill(d_out.f.begin() + std::size_t(n) * O, d_out.f.end(), 0.0f);  // padding rows add nothing
    void* sp = scratchpad.data();
    auto colsum = [n](const float* __restrict d, int cols, float* __restrict gb) {
      for (int r = 0; r < n; ++r)
        for (int c = 0; c < cols; ++c) gb[c] += d[std::size_t(r) * cols + c];
    };
    // the activation is > 0 exactly where the pre-activation was (rounding to bf16 keeps the sign;
    // only a denormal could round to zero); restrict: the buffers never alias, so the select vectorizes
    auto relu_gate = [this](std::vector<float>& d, const Act& act) {
      float* __restrict dp = d.data();
      const std::size_t n_i = d.size();
      if (bf16) {
        const int16_t* __restrict ab = reinterpret_cast<const int16_t*>(act.b.data());
        for (std::size_t i = 0; i < n_i; ++i) dp[i] = ab[i] > 0 ? dp[i] : 0.0f;
      } else {
        const float* __restrict af = act.f.data();
        for (std::size_t i = 0; i < n_i; ++i) dp[i] = af[i] > 0.0f ? dp[i] : 0.0f;
      }
    };
    // heads
    const void* dom = d_out.mm(bf16);
    g_head.run(stream, dom, h2.last(bf16), nullptr, g + head_w, sp);
    colsum(d_out.f.data(), O, g + head_b);
    // fc2 (ReLU gate: the activation is > 0 exactly where the pre-activation was)
    b_h2.run(stream, dom, w(head_w), nullptr, d_h2.f.data(), sp);
    relu_gate(d_h2.f, h2);
    const void* dh2 = d_h2.mm(bf16);
    g_fc2.run(stream, dh2, h1.last(bf16), nullptr, g + fc2_w, sp);
    colsum(d_h2.f.data(), H, g + fc2_b);
    // fc1
    b_h1.run(stream, dh2, w(fc2_w), nullptr, d_h1.f.data(), sp);
    relu_gate(d_h1.f, h1);
    const void* dh1 = d_h1.mm(bf16);
    g_fc1.run(stream, dh1, z.last(bf16), nullptr, g + fc1_w, sp);
    colsum(d_h1.f.data(), H, g + fc1_b);
    // encoder: its part of dz, gated
    b_z.run(stream, dh1, w(fc1_w), nullptr, d_z.data(), sp);
    if (attention) {  // the encoder's gradients over Eigen, for the n real rows
      for (int r = 0; r < n; ++r)
        std::memcpy(aws.d_att.data() + std::size_t(r) * EN, d_z.data() + std::size_t(r) * Z + s.own,
                    sizeof(float) * EN);
      attention_backward<float>(s, p, chunk(), aws, n, g);
      return;
    }
    {
      float* __restrict de = d_e.f.data();
      const float* __restrict ep = e.data();
      const float* __restrict dz = d_z.data() + s.own;
      for (int r = 0; r < M; ++r)
        for (int c = 0; c < EN; ++c) {
          std::size_t k = std::size_t(r) * EN + c;
          de[k] = ep[k] > 0.0f ? dz[std::size_t(r) * Z + c] : 0.0f;
        }
    }
    g_enc.run(stream, d_e.mm(bf16), x_at(x.last(bf16), s.own), nullptr, g + enc_w, sp);
    colsum(d_e.f.data(), EN, g + enc_b);
  }
};

namespace {
Precision checked(Precision p) {
  if (p == Precision::kBf16 && !bf16_runs())
    throw std::runtime_error("bf16: oneDNN has no bf16 matmul on this CPU (it needs AVX-512); use fp32");
  return p;
}
}  // namespace

DnnlNet::DnnlNet(const NetShape& s, Precision p, int rows) : impl_(std::make_unique<Impl>(s, checked(p), rows)) {}
DnnlNet::~DnnlNet() = default;
DnnlNet::DnnlNet(DnnlNet&&) noexcept = default;
DnnlNet& DnnlNet::operator=(DnnlNet&&) noexcept = default;
int DnnlNet::rows() const { return impl_->M; }
const uint16_t* DnnlNet::rounded() const { return impl_->pbp; }

void DnnlNet::set_params(const float* params, const uint16_t* rounded) {
  Impl& m = *impl_;
  m.p = params;
  if (!m.bf16) return;
  if (!rounded) to_bf16(params, m.pb.data(), m.pb.size());
  m.pbp = rounded ? rounded : m.pb.data();
}

// signals wait for the end of a call: oneDNN's jit gemm moves rsp off the stack (core/signals.hpp)
void DnnlNet::forward(const float* x, int n, float* out) {
  core::DeferSignals defer;
  impl_->forward(x, n, out);
}
void DnnlNet::backward(const float* d_out, int n, float* grad) {
  core::DeferSignals defer;
  impl_->backward(d_out, n, grad);
}

std::string DnnlNet::impl_info() const {
  const Impl& m = *impl_;
  return fmt::format("forward {}/{}/{}/{}, backward {}/{}/{}/{}/{}/{}/{}", m.f_enc.impl, m.f_fc1.impl, m.f_fc2.impl,
                     m.f_head.impl, m.g_head.impl, m.b_h2.impl, m.g_fc2.impl, m.b_h1.impl, m.g_fc1.impl, m.b_z.impl,
                     m.g_enc.impl);
}

}  // namespace airlane::train
