#include "train/ppo.hpp"

#include <cmath>

namespace airlane::train {

template <class S>
void log_softmax(const S* z, int k, S* logp) {
  S mx = z[0];
  for (int i = 1; i < k; ++i) mx = z[i] > mx ? z[i] : mx;
  S sum = 0;
  for (int i = 0; i < k; ++i) sum += std::exp(z[i] - mx);
  S lse = mx + std::log(sum);
  for (int i = 0; i < k; ++i) logp[i] = z[i] - lse;
}

template <class S>
double ppo_loss_grad(const PpoConfig& cfg, Workspace<S>& ws, int rows, const int32_t* action, const float* logp_old,
                     const float* adv, const float* ret, double weight, PpoStats& st) {
  const int k = int(ws.out.cols()) - 1;  // actions
  double total = 0;
  S z[8], lp[8], p[8];
  for (int r = 0; r < rows; ++r) {
    for (int i = 0; i < k; ++i) z[i] = ws.out(r, i);
    log_softmax(z, k, lp);
    S ent = 0;
    for (int i = 0; i < k; ++i) {
      p[i] = std::exp(lp[i]);
      ent -= p[i] * lp[i];
    }
    const int a = action[r];
    const S A = S(adv[r]);
    const S logratio = lp[a] - S(logp_old[r]);
    const S ratio = std::exp(logratio);
    const S lo = S(1) - S(cfg.clip), hi = S(1) + S(cfg.clip);
    const S clipped = ratio < lo ? lo : (ratio > hi ? hi : ratio);
    const S surr1 = ratio * A, surr2 = clipped * A;
    const S pg = -(surr1 < surr2 ? surr1 : surr2);
    // the gradient flows through the unclipped term only where it is the minimum
    const bool active = surr1 <= surr2;
    const S v = ws.out(r, k);
    const S dv = v - S(ret[r]);
    const S vl = S(0.5) * dv * dv;
    const double loss = double(pg) + cfg.vf_coef * double(vl) - cfg.ent_coef * double(ent);
    total += weight * loss;
    // d/dlogits: policy -A ratio (onehot - p); entropy: -c_e * (-p (log p + H))
    const S dlogp = active ? -A * ratio : S(0);
    for (int i = 0; i < k; ++i) {
      S g = dlogp * ((i == a ? S(1) : S(0)) - p[i]) + S(cfg.ent_coef) * p[i] * (lp[i] + ent);
      ws.d_out(r, i) = S(weight) * g;
    }
    ws.d_out(r, k) = S(weight) * S(cfg.vf_coef) * dv;
    st.policy_loss += double(pg);
    st.value_loss += double(vl);
    st.entropy += double(ent);
    st.approx_kl += double((ratio - S(1)) - logratio);
    st.clip_frac += std::fabs(double(ratio) - 1.0) > cfg.clip ? 1.0 : 0.0;
    st.n += 1;
  }
  return total;
}

void compute_gae(std::size_t n, const int32_t* next, const uint8_t* terminal, const float* reward, const float* value,
                 const float* boot, float gamma, float lambda, float* adv, float* ret) {
  for (std::size_t q = n; q-- > 0;) {
    float a;
    if (terminal[q]) {
      a = reward[q] - value[q];
    } else if (next[q] >= 0) {
      float delta = reward[q] + gamma * value[next[q]] - value[q];
      a = delta + gamma * lambda * adv[next[q]];
    } else {
      a = reward[q] + gamma * boot[q] - value[q];
    }
    adv[q] = a;
    ret[q] = a + value[q];
  }
}

template void log_softmax<float>(const float*, int, float*);
template void log_softmax<double>(const double*, int, double*);
template double ppo_loss_grad<float>(const PpoConfig&, Workspace<float>&, int, const int32_t*, const float*,
                                     const float*, const float*, double, PpoStats&);
template double ppo_loss_grad<double>(const PpoConfig&, Workspace<double>&, int, const int32_t*, const float*,
                                      const float*, const float*, double, PpoStats&);

}  // namespace airlane::train
