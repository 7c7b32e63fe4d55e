#include "train/learner.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <stdexcept>

#include "core/rng.hpp"

namespace airlane::train {

namespace {
// per shard: what the update gathers once (samples, sums for the explained variance, non-finite)
constexpr int kRolloutStats = 6;
// per shard and minibatch: the PPO terms and the sample count
constexpr int kStepStats = 6;
// rows of the tail networks, largest first: a shard's last rows run on the smallest that holds them
constexpr int kTailRows[] = {64, 32, 16};
constexpr int kTails = int(std::size(kTailRows));
// the fixed tree over shards [lo, hi): halves split at lo + (hi - lo) / 2. leaf(lo, hi) gives the
// buffer holding the sum of a range already summed (nullptr: not a leaf); elements [e0, e1) of the
// result are added in place into the leftmost leaf's buffer, which is returned
template <class Leaf>
float* tree_sum(int lo, int hi, const Leaf& leaf, std::size_t e0, std::size_t e1) {
  if (float* b = leaf(lo, hi)) return b;
  const int mid = lo + (hi - lo) / 2;
  float* a = tree_sum(lo, mid, leaf, e0, e1);
  const float* c = tree_sum(mid, hi, leaf, e0, e1);
  for (std::size_t i = e0; i < e1; ++i) a[i] += c[i];
  return a;
}

// whether [a, b) is a node of the tree over [lo, hi)
bool tree_node(int lo, int hi, int a, int b) {
  if (lo == a && hi == b) return true;
  if (hi - lo <= 1) return false;
  const int mid = lo + (hi - lo) / 2;
  if (b <= mid) return tree_node(lo, mid, a, b);
  if (a >= mid) return tree_node(mid, hi, a, b);
  return false;
}

// runs f(e0, e1) over [0, n) in blocks on T threads (one below kParallelMinParams: train/adam.hpp)
template <class F>
void blocks(std::size_t n, int T, const F& f) {
  constexpr std::size_t kBlock = 4096;
  const std::ptrdiff_t nb = std::ptrdiff_t((n + kBlock - 1) / kBlock);
#pragma omp parallel for schedule(dynamic, 1) num_threads(T) if (T > 1 && n >= kParallelMinParams)
  for (std::ptrdiff_t k = 0; k < nb; ++k) f(std::size_t(k) * kBlock, std::min(n, std::size_t(k + 1) * kBlock));
}

}  // namespace

Learner::Learner(Policy& pol, uint64_t seed, int shards, const Comm& comm)
    : pol_(pol), seed_(seed), comm_(comm), n_shard_(shards) {
  if (shards < comm.size()) {
    throw std::invalid_argument("the update has " + std::to_string(shards) + " shards, fewer than the " +
                                std::to_string(comm.size()) + " ranks");
  }
  first_ = block_lo(shards, comm.size(), comm.rank());
  local_ = block_lo(shards, comm.size(), comm.rank() + 1) - first_;
  const std::size_t P = pol.params.size();
  adam.resize(P);
  grad_.assign(P, 0.0f);
  shard_grad_.assign(std::size_t(local_) * P, 0.0f);
  const int R = comm.size();
  for (int r = 0; r <= R; ++r) rank_lo_.push_back(block_lo(shards, R, r));
  for (int r = 0; r < R; ++r) {
    stat_counts_.push_back(rank_lo_[r + 1] - rank_lo_[r]);
    subtrees_ = subtrees_ && tree_node(0, shards, rank_lo_[r], rank_lo_[r + 1]);
    slice_lo_.push_back(block_lo(int(P), R, r));
    slices_.push_back(block_lo(int(P), R, r + 1) - slice_lo_.back());
    gather_counts_.push_back(int(stat_counts_.back() * P));
  }
  slice_lo_.push_back(int(P));
  mine_.assign(std::size_t(R), slices_[std::size_t(comm.rank())]);
  if (R > 1 && subtrees_) recv_.assign(std::size_t(R) * std::size_t(mine_[0]), 0.0f);
  if (R > 1 && !subtrees_) all_grad_.assign(std::size_t(shards) * P, 0.0f);
  rows_.resize(std::size_t(local_));
  const int T = pol.threads(), F = pol.shape().inputs(), O = pol.shape().outputs();
  ws_.resize(T);
  for (auto& w : ws_) w.resize(pol.shape(), kChunk);
  if (pol.impl() == NetImpl::kEigen) {
    x_.assign(T, MatX<float>(kChunk, F));
  } else {
    xr_.assign(T, std::vector<float>(std::size_t(kChunk) * F));
    io_.assign(T, std::vector<float>(std::size_t(kChunk) * O));
    const Precision p = pol.impl() == NetImpl::kBf16 ? Precision::kBf16 : Precision::kFp32;
    for (int t = 0; t < T; ++t)
      for (int rows : kTailRows) tail_.emplace_back(pol.shape(), p, rows);
  }
  act_.assign(T, std::vector<int32_t>(kChunk));
  for (auto* v : {&logp_, &adv_, &ret_}) v->assign(T, std::vector<float>(kChunk));
}

void Learner::gather_shards(std::vector<double>& all, int width) {
  gather_counts_doubles_.resize(stat_counts_.size());
  for (std::size_t r = 0; r < stat_counts_.size(); ++r) gather_counts_doubles_[r] = stat_counts_[r] * width;
  comm_.allgather(all.data() + std::size_t(first_) * width, all.data(), gather_counts_doubles_);
}

void Learner::shard_gradient(const Rollout& ro, int j, int mb, int n_mb, const UpdateConfig& cfg,
                             const PpoConfig& ppo) {
  const int t = omp_get_thread_num(), F = ro.n_in, O = pol_.shape().outputs();
  const bool eigen = pol_.impl() == NetImpl::kEigen;
  const std::size_t P = grad_.size();
  const int s = first_ + j;
  float* g = shard_grad_.data() + std::size_t(j) * P;
  std::fill(g, g + P, 0.0f);
  const std::vector<int32_t>& rows = rows_[std::size_t(j)];
  const std::size_t n_s = rows.size();
  const std::size_t lo = n_s * std::size_t(mb) / std::size_t(n_mb), hi = n_s * std::size_t(mb + 1) / std::size_t(n_mb);
  const double mean = mb_mean_[std::size_t(mb)], sd = mb_sd_[std::size_t(mb)];
  const double weight = 1.0 / mb_count_[std::size_t(mb)];
  PpoStats st;
  Workspace<float>& ws = ws_[t];
  int m = 0;
  for (std::size_t c0 = lo; c0 < hi; c0 += std::size_t(m)) {
    // whole chunks, then the rest in tail-network pieces: a function of the shard's slice only
    const std::size_t left = hi - c0;
    DnnlNet* net = pol_.net(t);
    if (left < std::size_t(kChunk) && !eigen) {
      int k = 0;
      while (k + 1 < kTails && left <= std::size_t(kTailRows[k + 1])) ++k;
      net = &tail_[std::size_t(t) * kTails + std::size_t(k)];
    }
    m = int(std::min<std::size_t>(left, eigen ? kChunk : std::size_t(net->rows())));
    for (int r = 0; r < m; ++r) {
      const std::size_t q = std::size_t(rows[c0 + std::size_t(r)]);
      const float* src = ro.obs.data() + q * F;
      if (eigen) {
        for (int f = 0; f < F; ++f) x_[t](r, f) = src[f];
      } else {
        std::copy(src, src + F, xr_[t].data() + std::size_t(r) * F);
      }
      act_[t][r] = ro.action[q];
      logp_[t][r] = ro.logp[q];
      adv_[t][r] = cfg.normalize_adv ? float((ro.adv[q] - mean) / (sd + 1e-8)) : ro.adv[q];
      ret_[t][r] = ro.ret[q];
    }
    float* io = eigen ? nullptr : io_[t].data();
    if (eigen) {
      forward<float>(pol_.shape(), pol_.params.data(), x_[t].topRows(m), ws, m);
    } else {
      net->forward(xr_[t].data(), m, io);
      for (int r = 0; r < m; ++r)
        for (int k = 0; k < O; ++k) ws.out(r, k) = io[std::size_t(r) * O + k];
    }
    ppo_loss_grad<float>(ppo, ws, m, act_[t].data(), logp_[t].data(), adv_[t].data(), ret_[t].data(), weight, st);
    if (eigen) {
      backward<float>(pol_.shape(), pol_.params.data(), x_[t].topRows(m), ws, m, g);
    } else {
      for (int r = 0; r < m; ++r)
        for (int k = 0; k < O; ++k) io[std::size_t(r) * O + k] = ws.d_out(r, k);
      net->backward(io, m, g);
    }
  }
  double* out = stats_.data() + std::size_t(s) * kStepStats;
  out[0] = st.policy_loss, out[1] = st.value_loss, out[2] = st.entropy, out[3] = st.approx_kl, out[4] = st.clip_frac;
  out[5] = st.n;
}

void Learner::reduce_gradient() {
  const std::size_t P = grad_.size();
  const int T = pol_.threads(), R = comm_.size(), me = comm_.rank();
  float* local = shard_grad_.data();
  auto shard_leaf = [&](int lo, int hi) { return hi - lo == 1 ? local + std::size_t(lo - first_) * P : nullptr; };
  if (R == 1) {
    blocks(P, T, [&](std::size_t e0, std::size_t e1) { tree_sum(0, n_shard_, shard_leaf, e0, e1); });
    std::copy(local, local + P, grad_.data());
    return;
  }
  if (!subtrees_) {  // every shard's partial on every rank, then the whole tree
    comm_.allgather(local, all_grad_.data(), gather_counts_);
    float* all = all_grad_.data();
    auto leaf = [&](int lo, int hi) { return hi - lo == 1 ? all + std::size_t(lo) * P : nullptr; };
    blocks(P, T, [&](std::size_t e0, std::size_t e1) { tree_sum(0, n_shard_, leaf, e0, e1); });
    std::copy(all, all + P, grad_.data());
    return;
  }
  // this rank's subtree; then slice k of every rank's subtree sum to rank k, which finishes the
  // tree on its slice; the finished slices to everyone
  blocks(P, T, [&](std::size_t e0, std::size_t e1) { tree_sum(first_, first_ + local_, shard_leaf, e0, e1); });
  comm_.alltoall(local, slices_, recv_.data(), mine_);
  const std::size_t L = std::size_t(mine_[0]);
  float* recv = recv_.data();
  auto rank_leaf = [&](int lo, int hi) -> float* {
    for (int r = 0; r < R; ++r)
      if (rank_lo_[r] == lo && rank_lo_[r + 1] == hi) return recv + std::size_t(r) * L;
    return nullptr;
  };
  const float* sum = tree_sum(0, n_shard_, rank_leaf, 0, L);
  std::copy(sum, sum + L, grad_.data() + slice_lo_[me]);
  comm_.allgather(grad_.data() + slice_lo_[me], grad_.data(), slices_);
}

UpdateStats Learner::update(Rollout& ro, const UpdateConfig& cfg, float lr, float ent_coef, int64_t iteration) {
  UpdateStats us;
  const std::size_t n = ro.n;
  compute_gae(n, ro.next.data(), ro.terminal.data(), ro.reward.data(), ro.value.data(), ro.boot.data(), cfg.gamma,
              cfg.lambda, ro.adv.data(), ro.ret.data());
  for (auto& r : rows_) r.clear();
  for (std::size_t q = 0; q < n; ++q) {
    int j = ro.shard[q] - first_;
    if (j < 0 || j >= local_) throw std::logic_error("a sample of a shard this process does not compute");
    rows_[std::size_t(j)].push_back(int32_t(q));
  }
  // per shard: samples, sums of returns and residuals (explained variance), non-finite values
  stats_.assign(std::size_t(n_shard_) * std::max(kRolloutStats, kStepStats), 0.0);
  for (int j = 0; j < local_; ++j) {
    double* o = stats_.data() + std::size_t(first_ + j) * kRolloutStats;
    for (int32_t q : rows_[std::size_t(j)]) {
      double ret = ro.ret[std::size_t(q)], res = ret - ro.value[std::size_t(q)];
      o[0] += 1, o[1] += ret, o[2] += ret * ret, o[3] += res, o[4] += res * res;
      if (!std::isfinite(ro.adv[std::size_t(q)]) || !std::isfinite(ro.ret[std::size_t(q)])) o[5] = 1;
    }
  }
  gather_shards(stats_, kRolloutStats);
  double N = 0, sr = 0, sr2 = 0, sv = 0, sv2 = 0, bad = 0;
  for (int s = 0; s < n_shard_; ++s) {
    const double* o = stats_.data() + std::size_t(s) * kRolloutStats;
    N += o[0], sr += o[1], sr2 += o[2], sv += o[3], sv2 += o[4], bad += o[5];
  }
  if (bad > 0) {
    us.nonfinite = "advantages/returns";
    return us;
  }
  if (N == 0) return us;
  const double var_r = sr2 / N - (sr / N) * (sr / N), var_res = sv2 / N - (sv / N) * (sv / N);
  us.explained_var = var_r > 0 ? 1.0 - var_res / var_r : 0.0;
  PpoConfig ppo = cfg.ppo;
  ppo.ent_coef = ent_coef;
  const int n_mb = std::max<int>(1, int(int64_t(N) / cfg.minibatch));
  const int T = pol_.threads();
  const std::size_t P = grad_.size();
  for (int ep = 0; ep < cfg.epochs; ++ep) {
    // each shard's own Fisher-Yates, counter-based draws keyed by (shard, iteration, epoch)
#pragma omp parallel for schedule(dynamic, 1) num_threads(T)
    for (int j = 0; j < local_; ++j) {
      std::vector<int32_t>& r = rows_[std::size_t(j)];
      std::sort(r.begin(), r.end());
      for (std::size_t q = r.size(); q-- > 1;) {
        double u = core::draw_uniform({seed_, core::Stream::kShuffle}, uint32_t(first_ + j), uint32_t(iteration),
                                      (uint64_t(ep) << 40) | q);
        std::swap(r[q], r[std::min(q, std::size_t(u * double(q + 1)))]);
      }
    }
    // the advantage mean and spread of every minibatch, summed over shards in shard order
    mb_stats_.assign(std::size_t(n_shard_) * n_mb * 3, 0.0);
    for (int j = 0; j < local_; ++j) {
      const std::vector<int32_t>& r = rows_[std::size_t(j)];
      double* o = mb_stats_.data() + std::size_t(first_ + j) * n_mb * 3;
      for (int mb = 0; mb < n_mb; ++mb) {
        std::size_t lo = r.size() * std::size_t(mb) / n_mb, hi = r.size() * std::size_t(mb + 1) / n_mb;
        for (std::size_t k = lo; k < hi; ++k) {
          double a = ro.adv[std::size_t(r[k])];
          o[mb * 3] += 1, o[mb * 3 + 1] += a, o[mb * 3 + 2] += a * a;
        }
      }
    }
    gather_shards(mb_stats_, n_mb * 3);
    mb_mean_.assign(std::size_t(n_mb), 0.0), mb_sd_.assign(std::size_t(n_mb), 0.0),
        mb_count_.assign(std::size_t(n_mb), 0.0);
    for (int mb = 0; mb < n_mb; ++mb) {
      double c = 0, s1 = 0, s2 = 0;
      for (int s = 0; s < n_shard_; ++s) {
        const double* o = mb_stats_.data() + (std::size_t(s) * n_mb + mb) * 3;
        c += o[0], s1 += o[1], s2 += o[2];
      }
      mb_count_[mb] = std::max(1.0, c);
      mb_mean_[mb] = s1 / mb_count_[mb];
      mb_sd_[mb] = std::sqrt(std::max(0.0, s2 / mb_count_[mb] - mb_mean_[mb] * mb_mean_[mb]));
    }
    for (int mb = 0; mb < n_mb; ++mb) {
#pragma omp parallel num_threads(T)
      {
        omp_set_num_threads(1);  // this thread's oneDNN calls run on it alone (Policy::infer)
        if (DnnlNet* net = pol_.net(omp_get_thread_num())) {
          net->set_params(pol_.params.data());
          for (int k = 0; k < kTails; ++k)
            tail_[std::size_t(omp_get_thread_num()) * kTails + std::size_t(k)].set_params(pol_.params.data(),
                                                                                          net->rounded());
        }
        // dynamic: shards differ in samples and the cores in speed; a shard's result does not depend on
        // the thread that computes it
#pragma omp for schedule(dynamic, 1)
        for (int j = 0; j < local_; ++j) shard_gradient(ro, j, mb, n_mb, cfg, ppo);
      }
      reduce_gradient();
      gather_shards(stats_, kStepStats);
      for (int s = 0; s < n_shard_; ++s) {
        const double* o = stats_.data() + std::size_t(s) * kStepStats;
        us.ppo.add(PpoStats{o[0], o[1], o[2], o[3], o[4], o[5]});
      }
      double norm = global_norm(grad_.data(), P, T);
      if (!std::isfinite(norm)) {
        us.nonfinite = "gradient";
        return us;
      }
      clip_to_norm(grad_.data(), P, norm, cfg.max_grad_norm);
      us.grad_norm += norm;
      adam_step(cfg.adam, adam, pol_.params.data(), grad_.data(), P, lr, T);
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
