#include "train/learner.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "core/rng.hpp"

namespace airlane::train {

Learner::Learner(Policy& pol, uint64_t seed) : pol_(pol), seed_(seed) {
  std::size_t n = pol.params.size();
  adam.resize(n);
  grad_.assign(n, 0.0f);
  thread_grad_.assign(pol.threads(), std::vector<float>(n, 0.0f));
  ws_.resize(pol.threads());
  for (auto& w : ws_) w.resize(pol.shape(), kChunk);
  thread_stats_.resize(pol.threads());
  thread_loss_.resize(pol.threads());
  chunk_io_.assign(pol.threads(), std::vector<float>(std::size_t(kChunk) * pol.shape().outputs()));
}

double Learner::loss_and_grad(const Rollout& ro, const int32_t* rows, int n, const UpdateConfig& cfg,
                              const PpoConfig& ppo, PpoStats& st) {
  const int F = ro.n_in, O = pol_.shape().outputs();
  const bool eigen = pol_.impl() == NetImpl::kEigen;
  if (std::size_t(n) > act_.size()) {  // grows to the largest minibatch, then never again
    act_.resize(n);
    logp_.resize(n);
    adv_.resize(n);
    ret_.resize(n);
    if (eigen) x_.resize(n, F);
    else xr_.resize(std::size_t(n) * F);
  }
  const int T = pol_.threads();
  // gather the minibatch (samples as rows: column-major for Eigen, row-major for oneDNN)
#pragma omp parallel for schedule(static) num_threads(T)
  for (int r = 0; r < n; ++r) {
    std::size_t q = std::size_t(rows[r]);
    const float* src = ro.obs.data() + q * F;
    if (eigen) {
      for (int f = 0; f < F; ++f) x_(r, f) = src[f];
    } else {
      std::copy(src, src + F, xr_.data() + std::size_t(r) * F);
    }
    act_[r] = ro.action[q];
    logp_[r] = ro.logp[q];
    adv_[r] = ro.adv[q];
    ret_[r] = ro.ret[q];
  }
  // normalise its advantages (in sample order: one exact result)
  double mean = 0, sq = 0;
  for (int r = 0; r < n; ++r) mean += adv_[r];
  mean /= n;
  for (int r = 0; r < n; ++r) sq += (adv_[r] - mean) * (adv_[r] - mean);
  double sd = std::sqrt(sq / n);
  if (cfg.normalize_adv)
    for (int r = 0; r < n; ++r) adv_[r] = float((adv_[r] - mean) / (sd + 1e-8));
  const int n_chunk = (n + kChunk - 1) / kChunk;
  const double weight = 1.0 / n;
#pragma omp parallel num_threads(T)
  {
    int t = omp_get_thread_num();
    std::fill(thread_grad_[t].begin(), thread_grad_[t].end(), 0.0f);
    thread_stats_[t] = PpoStats{};
    thread_loss_[t] = 0;
    Workspace<float>& ws = ws_[t];
    DnnlNet* net = pol_.net(t);
    if (net) net->set_params(pol_.params.data());
    float* io = chunk_io_[t].data();
#pragma omp for schedule(static)
    for (int c = 0; c < n_chunk; ++c) {
      int r0 = c * kChunk, m = std::min(kChunk, n - r0);
      if (eigen) {
        forward<float>(pol_.shape(), pol_.params.data(), x_.middleRows(r0, m), ws, m);
      } else {
        net->forward(xr_.data() + std::size_t(r0) * F, m, io);
        for (int r = 0; r < m; ++r)
          for (int k = 0; k < O; ++k) ws.out(r, k) = io[std::size_t(r) * O + k];
      }
      thread_loss_[t] += ppo_loss_grad<float>(ppo, ws, m, act_.data() + r0, logp_.data() + r0, adv_.data() + r0,
                                              ret_.data() + r0, weight, thread_stats_[t]);
      if (eigen) {
        backward<float>(pol_.shape(), pol_.params.data(), x_.middleRows(r0, m), ws, m, thread_grad_[t].data());
      } else {
        for (int r = 0; r < m; ++r)
          for (int k = 0; k < O; ++k) io[std::size_t(r) * O + k] = ws.d_out(r, k);
        net->backward(io, m, thread_grad_[t].data());
      }
    }
  }
  // sum in thread order: deterministic for a thread count
  std::fill(grad_.begin(), grad_.end(), 0.0f);
  double loss = 0;
  for (int t = 0; t < T; ++t) {
    const float* g = thread_grad_[t].data();
    for (std::size_t i = 0; i < grad_.size(); ++i) grad_[i] += g[i];
    st.add(thread_stats_[t]);
    loss += thread_loss_[t];
  }
  return loss;
}

UpdateStats Learner::update(Rollout& ro, const UpdateConfig& cfg, float lr, float ent_coef, int64_t iteration) {
  UpdateStats us;
  const std::size_t n = ro.n;
  if (n == 0) return us;
  compute_gae(n, ro.next.data(), ro.terminal.data(), ro.reward.data(), ro.value.data(), ro.boot.data(), cfg.gamma,
              cfg.lambda, ro.adv.data(), ro.ret.data());
  // explained variance of the returns by the values
  double mr = 0, mv = 0;
  for (std::size_t q = 0; q < n; ++q) mr += ro.ret[q];
  mr /= double(n);
  double var_r = 0, var_res = 0;
  for (std::size_t q = 0; q < n; ++q) {
    var_r += (ro.ret[q] - mr) * (ro.ret[q] - mr);
    double res = ro.ret[q] - ro.value[q];
    mv += res;
    var_res += res * res;
  }
  mv /= double(n);
  var_res = var_res / double(n) - mv * mv;
  us.explained_var = var_r > 0 ? 1.0 - var_res / (var_r / double(n)) : 0.0;
  for (std::size_t q = 0; q < n; ++q) {
    if (!std::isfinite(ro.adv[q]) || !std::isfinite(ro.ret[q])) {
      us.nonfinite = "advantages/returns";
      return us;
    }
  }
  PpoConfig ppo = cfg.ppo;
  ppo.ent_coef = ent_coef;
  perm_.resize(n);
  const int n_mb = std::max<int>(1, int(n / std::size_t(cfg.minibatch)));
  for (int ep = 0; ep < cfg.epochs; ++ep) {
    // Fisher-Yates with counter-based draws keyed by (iteration, epoch)
    for (std::size_t q = 0; q < n; ++q) perm_[q] = int32_t(q);
    for (std::size_t q = n - 1; q > 0; --q) {
      double u = core::draw_uniform({seed_, core::Stream::kShuffle}, 0, uint32_t(iteration),
                                    (uint64_t(ep) << 40) | q);
      std::size_t j = std::min(q, std::size_t(u * double(q + 1)));
      std::swap(perm_[q], perm_[j]);
    }
    for (int mb = 0; mb < n_mb; ++mb) {
      std::size_t lo = n * std::size_t(mb) / n_mb, hi = n * std::size_t(mb + 1) / n_mb;
      loss_and_grad(ro, perm_.data() + lo, int(hi - lo), cfg, ppo, us.ppo);
      double norm = global_norm(grad_.data(), grad_.size());
      if (!std::isfinite(norm)) {
        us.nonfinite = "gradient";
        return us;
      }
      us.grad_norm += clip_global_norm(grad_.data(), grad_.size(), cfg.max_grad_norm);
      adam_step(cfg.adam, adam, pol_.params.data(), grad_.data(), grad_.size(), lr);
      us.minibatches++;
    }
  }
  for (float p : pol_.params) {
    if (!std::isfinite(p)) {
      us.nonfinite = "parameters";
      return us;
    }
  }
  us.grad_norm /= std::max(1, us.minibatches);
  return us;
}

}  // namespace airlane::train
