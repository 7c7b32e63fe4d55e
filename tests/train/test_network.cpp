#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "core/rng.hpp"
#include "train/adam.hpp"
#include "train/mlp.hpp"
#include "train/ppo.hpp"

using namespace airlane::train;

namespace {

struct Batch {
  MatX<double> x;
  std::vector<int32_t> action;
  std::vector<float> logp_old, adv, ret;
};

Batch make_batch(const NetShape& s, int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Batch b;
  b.x.resize(n, s.inputs());
  for (int r = 0; r < n; ++r)
    for (int f = 0; f < s.inputs(); ++f) b.x(r, f) = u(rng);
  for (int r = 0; r < n; ++r) {
    b.action.push_back(int32_t(r % 3));
    b.logp_old.push_back(float(std::log(1.0 / 3) + 0.3 * u(rng)));  // some ratios beyond the clip
    b.adv.push_back(float(u(rng)));
    b.ret.push_back(float(u(rng)));
  }
  return b;
}

double loss_of(const NetShape& s, const std::vector<double>& p, const Batch& b, Workspace<double>& ws,
               const PpoConfig& cfg) {
  int n = int(b.x.rows());
  forward<double>(s, p.data(), b.x, ws, n);
  PpoStats st;
  return ppo_loss_grad<double>(cfg, ws, n, b.action.data(), b.logp_old.data(), b.adv.data(), b.ret.data(), 1.0 / n, st);
}

}  // namespace

TEST_CASE("parameter layout: PyTorch tensor shapes, contiguous, in the documented order") {
  NetShape s;
  ParamLayout l(s);
  CHECK(l.get("encoder.weight").rows == 32);
  CHECK(l.get("encoder.weight").cols == 24);
  CHECK(l.get("fc1.weight").cols == 38);
  CHECK(l.get("fc2.weight").rows == 256);
  CHECK(l.get("policy.weight").rows == 3);
  CHECK(l.get("value.weight").rows == 1);
  CHECK(l.get("value.weight").offset == l.get("policy.weight").offset + 3 * 256);  // one (4 x 256) head
  CHECK(l.get("value.bias").offset == l.get("policy.bias").offset + 3);
  CHECK(l.total == std::size_t(32 * 24 + 32 + 256 * 38 + 256 + 256 * 256 + 256 + 4 * 256 + 4));
}

// an attention network over 4 neighbours; sample 0 sees none, sample 1 all four, the rest a random
// subset (a neighbour is real when its separation feature, its block's second, is > 0)
NetShape attention_shape() {
  NetShape s;
  s.encoder = Encoder::kAttention;
  s.nb = 4 * NetShape::kNbFeatures;
  s.enc = 8;
  s.heads = 2;
  s.head_dim = 3;
  s.hidden = 24;
  return s;
}
void set_neighbours(const NetShape& s, MatX<double>& x) {
  for (int j = 0; j < s.neighbours(); ++j) {
    const int c = s.own + NetShape::kNbFeatures * j;
    for (int f = 0; f < NetShape::kNbFeatures; ++f) x(0, c + f) = 0;
    x(1, c + 1) = 0.5;
  }
}

TEST_CASE("parameter layout of the attention encoder: PyTorch shapes, independent of the neighbour count") {
  NetShape s;
  s.encoder = Encoder::kAttention;
  s.nb = 8 * NetShape::kNbFeatures;
  ParamLayout l(s);
  CHECK(l.get("attn.embed.weight").rows == 32);
  CHECK(l.get("attn.embed.weight").cols == 8);
  CHECK(l.get("attn.query.weight").rows == 32);  // 2 heads x 16
  CHECK(l.get("attn.query.weight").cols == 6);
  CHECK(l.get("attn.key.weight").cols == 32);
  CHECK(l.get("attn.value.weight").rows == 32);
  CHECK(l.get("fc1.weight").cols == 6 + 32);
  CHECK(l.tensors.front().offset == 0);
  CHECK(l.get("fc1.weight").offset == std::size_t(32 * 8 + 32 + 32 * 6 + 32 + 32 * 32 + 32 * 32));
  NetShape three = s;
  three.nb = 3 * NetShape::kNbFeatures;
  CHECK(ParamLayout(three).total == l.total);
  CHECK(three.same_weights(s));
  NetShape paper;
  CHECK(!paper.same_weights(s));
}

TEST_CASE("finite-difference check of every parameter tensor under the full PPO loss") {
  NetShape s;
  s.hidden = 24;  // a narrower net keeps the check fast; the code path is the same
  s.enc = 8;
  bool attention = false;
  SUBCASE("paper encoder") {}
  SUBCASE("attention encoder") {
    s = attention_shape();
    attention = true;
  }
  ParamLayout l(s);
  std::vector<float> pf(l.total);
  init_params(s, pf.data(), 3);
  std::vector<double> p(pf.begin(), pf.end());
  // biases non-zero, policy head larger, so every term has a visible gradient
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (const auto& t : l.tensors)
    for (std::size_t i = 0; i < t.size(); ++i)
      if (t.cols == 1 || t.name == "policy.weight") p[t.offset + i] += u(rng);
  Batch b = make_batch(s, 24, 5);
  if (attention) set_neighbours(s, b.x);
  PpoConfig cfg;
  cfg.ent_coef = 0.05f;
  Workspace<double> ws;
  ws.resize(s, 24);
  loss_of(s, p, b, ws, cfg);
  std::vector<double> g(l.total, 0.0);
  backward<double>(s, p.data(), b.x, ws, 24, g.data());
  for (const auto& t : l.tensors) {
    CAPTURE(t.name);
    double worst = 0;
    for (std::size_t k = 0; k < std::min<std::size_t>(t.size(), 40); ++k) {
      std::size_t i = t.offset + (k * 7919) % t.size();
      const double h = 1e-6;
      double keep = p[i];
      p[i] = keep + h;
      double lp = loss_of(s, p, b, ws, cfg);
      p[i] = keep - h;
      double lm = loss_of(s, p, b, ws, cfg);
      p[i] = keep;
      double fd = (lp - lm) / (2 * h);
      double err = std::fabs(fd - g[i]) / std::max(1e-6, std::fabs(fd) + std::fabs(g[i]));
      worst = std::max(worst, std::fabs(fd - g[i]) > 1e-8 ? err : 0.0);
    }
    CHECK(worst < 1e-5);
  }
}

TEST_CASE("attention: permuting the neighbours or adding missing ones changes nothing; no neighbour, a = 0") {
  NetShape s = attention_shape();
  ParamLayout l(s);
  std::vector<float> pf(l.total);
  init_params(s, pf.data(), 4);
  std::vector<double> p(pf.begin(), pf.end());
  for (std::size_t i = 0; i < l.get("attn.query.weight").size(); ++i) p[l.get("attn.query.weight").offset + i] *= 5;
  Batch b = make_batch(s, 16, 8);
  set_neighbours(s, b.x);
  Workspace<double> ws;
  ws.resize(s, 16);
  forward<double>(s, p.data(), b.x, ws, 16);
  MatX<double> out = ws.out.topRows(16), enc = ws.e.topRows(16);
  CHECK(enc.row(0).cwiseAbs().maxCoeff() == 0.0);  // sample 0 sees no neighbour
  CHECK(enc.row(1).cwiseAbs().maxCoeff() > 0.0);
  // the neighbour blocks reversed: the same outputs (up to the order of the sums)
  MatX<double> rev = b.x;
  const int F = NetShape::kNbFeatures, N = s.neighbours();
  for (int j = 0; j < N; ++j) rev.middleCols(s.own + F * j, F) = b.x.middleCols(s.own + F * (N - 1 - j), F);
  forward<double>(s, p.data(), rev, ws, 16);
  CHECK((ws.out.topRows(16) - out).cwiseAbs().maxCoeff() < 1e-12);
  // two more, missing, neighbours (all-zero blocks): bit for bit the same, same weights
  NetShape wide = s;
  wide.nb += 2 * F;
  MatX<double> xw = MatX<double>::Zero(16, wide.inputs());
  xw.leftCols(s.inputs()) = b.x;
  Workspace<double> ww;
  ww.resize(wide, 16);
  forward<double>(wide, p.data(), xw, ww, 16);
  CHECK(ww.out.topRows(16) == out);
  // and the attention weights of a sample sum to 1 per head over its real neighbours
  for (int r = 1; r < 16; ++r) {
    for (int h = 0; h < s.heads; ++h) {
      double sum = 0, real = 0;
      for (int j = 0; j < N; ++j) sum += ws.alpha(r * N + j, h), real += ws.mask(r, j);
      CHECK(sum == doctest::Approx(real > 0 ? 1.0 : 0.0));
    }
  }
}

TEST_CASE("the float network agrees with the double reference") {
  NetShape s;
  SUBCASE("paper encoder") {}
  SUBCASE("attention encoder") {
    s.encoder = Encoder::kAttention;
    s.nb = 8 * NetShape::kNbFeatures;
  }
  ParamLayout l(s);
  std::vector<float> pf(l.total);
  init_params(s, pf.data(), 11);
  std::vector<double> pd(pf.begin(), pf.end());
  Batch b = make_batch(s, 300, 2);
  MatX<float> xf = b.x.cast<float>();
  Workspace<float> wf;
  Workspace<double> wd;
  wf.resize(s, 300);
  wd.resize(s, 300);
  forward<float>(s, pf.data(), xf, wf, 300);
  forward<double>(s, pd.data(), b.x, wd, 300);
  CHECK((wf.out.cast<double>() - wd.out).cwiseAbs().maxCoeff() < 1e-5);
}

TEST_CASE("PPO loss on a tiny batch, by hand") {
  NetShape s;
  Workspace<double> ws;
  ws.resize(s, 3);
  // logits and values chosen directly
  ws.out.setZero();
  ws.out(0, 3) = 0.5;            // uniform policy, V = 0.5
  ws.out(1, 0) = std::log(2.0);  // p = (0.5, 0.25, 0.25), V = 0
  ws.out(2, 0) = std::log(2.0);
  std::vector<int32_t> a = {0, 0, 0};
  const float third = float(std::log(1.0 / 3));
  std::vector<float> logp_old = {third, third, third}, adv = {1, 1, -1}, ret = {1, 0, 0};
  PpoConfig cfg;  // clip 0.2, vf 0.5, entropy 0.01
  PpoStats st;
  double loss = ppo_loss_grad<double>(cfg, ws, 3, a.data(), logp_old.data(), adv.data(), ret.data(), 1.0 / 3, st);
  double h0 = std::log(3.0), h1 = -(0.5 * std::log(0.5) + 2 * 0.25 * std::log(0.25));
  double ratio = 0.5 / (1.0 / 3);  // 1.5
  // sample 0: ratio 1, pg = -1; value 0.5 (0.5 - 1)^2; sample 1: clipped at 1.2, pg = -1.2;
  // sample 2: A = -1, min(-1.5, -1.2) = -1.5, pg = +1.5
  double want = (-1 + 0.5 * 0.125 - 0.01 * h0 + -1.2 - 0.01 * h1 + 1.5 - 0.01 * h1) / 3;
  CHECK(loss == doctest::Approx(want).epsilon(1e-6));
  CHECK(st.clip_frac == 2);  // |ratio - 1| > 0.2 for samples 1 and 2
  // the clipped sample passes no policy gradient, only the entropy term's
  double p1[3] = {0.5, 0.25, 0.25};
  for (int k = 0; k < 3; ++k) {
    double ent_g = 0.01 * p1[k] * (std::log(p1[k]) + h1);
    CHECK(ws.d_out(1, k) == doctest::Approx(ent_g / 3).epsilon(1e-6));
    // sample 2: -A ratio (onehot - p) with A = -1
    double pg_g = 1.0 * ratio * ((k == 0 ? 1.0 : 0.0) - p1[k]);
    CHECK(ws.d_out(2, k) == doctest::Approx((pg_g + ent_g) / 3).epsilon(1e-6));
  }
  CHECK(ws.d_out(0, 3) == doctest::Approx(0.5 * (0.5 - 1.0) / 3).epsilon(1e-9));
}

TEST_CASE("Adam matches hand-computed steps") {
  AdamConfig cfg;
  cfg.lr = 0.1f;
  cfg.eps = 1e-8f;
  AdamState st;
  st.resize(1);
  float p = 1.0f;
  float g = 0.5f;
  adam_step(cfg, st, &p, &g, 1, cfg.lr);
  CHECK(p == doctest::Approx(0.9).epsilon(1e-6));  // first step moves by lr
  g = -1.0f;
  adam_step(cfg, st, &p, &g, 1, cfg.lr);
  // m = 0.9*0.05 - 0.1 = -0.055, v = 0.999*0.00025 + 0.001 = 0.00124975
  double mhat = -0.055 / (1 - 0.81), vhat = 0.00124975 / (1 - 0.998001);
  CHECK(p == doctest::Approx(0.9 - 0.1 * mhat / (std::sqrt(vhat) + 1e-8)).epsilon(1e-6));
  CHECK(st.t == 2);
}

TEST_CASE("global-norm clipping") {
  float g[2] = {3, 4};
  CHECK(clip_global_norm(g, 2, 1.0) == doctest::Approx(5));
  CHECK(g[0] == doctest::Approx(0.6).epsilon(1e-6));
  CHECK(g[1] == doctest::Approx(0.8).epsilon(1e-6));
  float h[2] = {0.3f, 0.4f};
  clip_global_norm(h, 2, 1.0);
  CHECK(h[0] == 0.3f);  // below the limit: untouched
  float k[2] = {3, 4};
  clip_to_norm(k, 2, 5.0, 1.0);  // the norm given: the same scaling
  CHECK(k[0] == g[0]);
  CHECK(k[1] == g[1]);
}

TEST_CASE("global norm: a long-double reference, the same bits on one and two threads") {
  // the last above kParallelMinParams, where two threads run
  for (std::size_t n :
       {std::size_t(1), std::size_t(63), std::size_t(1000), std::size_t(78755), kParallelMinParams + 77}) {
    std::vector<float> g(n);
    long double ref = 0;
    for (std::size_t i = 0; i < n; ++i) {
      g[i] = float(std::sin(0.7 * double(i) + 0.1));
      ref += (long double)g[i] * g[i];
    }
    const double one = global_norm(g.data(), n, 1);
    CHECK(one == doctest::Approx(double(std::sqrt(ref))).epsilon(1e-13));
    CHECK(global_norm(g.data(), n, 2) == one);
  }
}

TEST_CASE("Adam in SIMD blocks on one and two threads gives the bits of a plain element loop") {
  // above kParallelMinParams (two threads run) and not a multiple of any vector width or block
  const std::size_t n = kParallelMinParams + 10007;
  std::vector<float> p1(n), g(n);
  for (std::size_t i = 0; i < n; ++i) p1[i] = float(std::sin(double(i))), g[i] = float(std::cos(0.3 * double(i)));
  std::vector<float> p2 = p1, pr = p1, mr(n, 0.0f), vr(n, 0.0f);
  AdamConfig cfg;
  AdamState a, b;
  a.resize(n), b.resize(n);
  for (int k = 0; k < 3; ++k) {
    adam_step(cfg, a, p1.data(), g.data(), n, 1e-3f, 1);
    adam_step(cfg, b, p2.data(), g.data(), n, 1e-3f, 2);
    const float b1 = cfg.beta1, b2 = cfg.beta2;
    const float bc1 = 1.0f - float(std::pow(double(b1), double(k + 1)));
    const float bc2 = 1.0f - float(std::pow(double(b2), double(k + 1)));
    const float step = 1e-3f / bc1, inv_sqrt_bc2 = 1.0f / std::sqrt(bc2);
    for (std::size_t i = 0; i < n; ++i) {
      mr[i] = b1 * mr[i] + (1.0f - b1) * g[i];
      vr[i] = b2 * vr[i] + (1.0f - b2) * g[i] * g[i];
      pr[i] -= step * mr[i] / (std::sqrt(vr[i]) * inv_sqrt_bc2 + cfg.eps);
    }
  }
  CHECK(p1 == pr);
  CHECK(a.m == mr);
  CHECK(a.v == vr);
  CHECK(p1 == p2);
  CHECK(a.m == b.m);
  CHECK(a.v == b.v);
  CHECK(p1[1] != doctest::Approx(std::sin(1.0)));  // it moved
}

TEST_CASE("GAE and Monte-Carlo returns against a plain per-trajectory loop") {
  // three aircraft interleaved in time: A terminal after 4 steps, B cut by the horizon after 3
  // (bootstrapped), C a single terminal step; then B's slot reused by D (never linked to B)
  struct T {
    int traj;
    float r, v;
  };
  std::vector<T> ts = {{0, -0.1f, 0.5f}, {1, 0.0f, 0.2f},  {0, -0.05f, 0.4f}, {2, -1.0f, -0.3f}, {1, -0.2f, 0.1f},
                       {0, 0.0f, 0.3f},  {1, -0.1f, 0.0f}, {0, -1.0f, -0.2f}, {3, -0.07f, 0.25f}};
  const float boot_b = 0.7f;
  std::size_t n = ts.size();
  std::vector<int32_t> next(n, -1);
  std::vector<uint8_t> term(n, 0);
  std::vector<float> r(n), v(n), boot(n, 0), adv(n), ret(n);
  for (std::size_t i = 0; i < n; ++i) {
    r[i] = ts[i].r;
    v[i] = ts[i].v;
    for (std::size_t j = i + 1; j < n; ++j)
      if (ts[j].traj == ts[i].traj) {
        next[i] = int32_t(j);
        break;
      }
  }
  term[7] = 1;  // A ends
  term[3] = 1;  // C ends
  term[8] = 1;  // D ends
  boot[6] = boot_b;
  for (float lambda : {0.95f, 1.0f}) {
    const float gamma = 0.99f;
    compute_gae(n, next.data(), term.data(), r.data(), v.data(), boot.data(), gamma, lambda, adv.data(), ret.data());
    // reference: per trajectory, A_t = sum_k (gamma lambda)^k delta_{t+k}
    std::vector<std::vector<std::size_t>> traj(4);
    for (std::size_t i = 0; i < n; ++i) traj[ts[i].traj].push_back(i);
    for (int k = 0; k < 4; ++k) {
      const auto& idx = traj[k];
      for (std::size_t a = 0; a < idx.size(); ++a) {
        double sum = 0, w = 1;
        for (std::size_t c = a; c < idx.size(); ++c) {
          bool last = c + 1 == idx.size();
          double vnext = last ? (term[idx[c]] ? 0.0 : boot[idx[c]]) : v[idx[c + 1]];
          double delta = r[idx[c]] + gamma * vnext - v[idx[c]];
          sum += w * delta;
          w *= gamma * lambda;
        }
        CAPTURE(k);
        CHECK(adv[idx[a]] == doctest::Approx(sum).epsilon(1e-5));
        CHECK(ret[idx[a]] == doctest::Approx(sum + v[idx[a]]).epsilon(1e-5));
      }
    }
    if (lambda == 1.0f) {
      // Monte-Carlo: A's first return is the discounted reward sum
      double mc = -0.1 + 0.99 * (-0.05) + 0.99 * 0.99 * 0.0 + 0.99 * 0.99 * 0.99 * (-1.0);
      CHECK(ret[0] == doctest::Approx(mc).epsilon(1e-5));
    }
  }
}

TEST_CASE("the gradient's bits do not depend on where the parameters and the gradient lie in memory") {
  // found in training: Eigen's vectorised colwise().sum() of a row-major block peels by the
  // destination's alignment, so a bias gradient rounded differently from one run to the next
  for (Encoder enc : {Encoder::kPaper, Encoder::kAttention}) {
    NetShape s;
    s.encoder = enc;
    s.nb = 6 * NetShape::kNbFeatures;
    ParamLayout l(s);
    std::vector<float> base(l.total);
    init_params(s, base.data(), 3);
    const int n = 100;
    MatX<float> x = make_batch(s, n, 1).x.cast<float>();
    Workspace<float> ws;
    ws.resize(s, 512);
    std::vector<float> want;
    for (int shift = 0; shift < 16; ++shift) {
      std::vector<float> pbuf(l.total + 16), gbuf(l.total + 16, 0.0f);
      std::copy(base.begin(), base.end(), pbuf.begin() + shift);
      forward<float>(s, pbuf.data() + shift, x, ws, n);
      for (int r = 0; r < n; ++r)
        for (int k = 0; k < 4; ++k) ws.d_out(r, k) = 0.1f * float(r % 7) - 0.3f + float(k);
      float* g = gbuf.data() + (15 - shift);
      backward<float>(s, pbuf.data() + shift, x, ws, n, g);
      std::vector<float> got(g, g + l.total);
      if (shift == 0) want = got;
      CAPTURE(shift);
      CHECK(got == want);
    }
  }
}
