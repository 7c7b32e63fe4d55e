#include "core/stats.hpp"

#include <cmath>
#include <limits>

#include "core/error.hpp"

namespace airlane::core {

namespace {

// the continued fraction of I_x(a, b) (modified Lentz), valid for x < (a + 1) / (a + b + 2)
double beta_fraction(double a, double b, double x) {
  constexpr double kTiny = 1e-300, kEps = 1e-15;
  double c = 1, d = 1 - (a + b) * x / (a + 1);
  if (std::fabs(d) < kTiny) d = kTiny;
  d = 1 / d;
  double h = d;
  for (int m = 1; m <= 100000; ++m) {
    double m2 = 2.0 * m;
    double num = m * (b - m) * x / ((a + m2 - 1) * (a + m2));
    d = 1 + num * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1 + num / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1 / d;
    h *= d * c;
    num = -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1));
    d = 1 + num * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1 + num / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1 / d;
    double step = d * c;
    h *= step;
    if (std::fabs(step - 1) < kEps) break;
  }
  return h;
}

// the smallest p in [0, 1] with f(p) >= target, f increasing (bisection to double precision)
template <class F>
double invert(F&& f, double target) {
  double lo = 0, hi = 1;
  for (int it = 0; it < 200 && hi - lo > 1e-17 * (1 + hi); ++it) {
    double mid = 0.5 * (lo + hi);
    if (f(mid) >= target)
      hi = mid;
    else
      lo = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

double incomplete_beta(double a, double b, double x) {
  if (x <= 0) return 0;
  if (x >= 1) return 1;
  double ln_front = std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x);
  if (x < (a + 1) / (a + b + 2)) return std::exp(ln_front) * beta_fraction(a, b, x) / a;
  return 1 - std::exp(ln_front) * beta_fraction(b, a, 1 - x) / b;
}

double incomplete_gamma(double a, double x) {
  if (x <= 0) return 0;
  double ln_front = a * std::log(x) - x - std::lgamma(a);
  if (x < a + 1) {  // the series
    double term = 1 / a, sum = term;
    for (int n = 1; n < 100000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::fabs(term) < std::fabs(sum) * 1e-16) break;
    }
    return sum * std::exp(ln_front);
  }
  // the continued fraction of Q (modified Lentz)
  constexpr double kTiny = 1e-300;
  double b = x + 1 - a, c = 1 / kTiny, d = 1 / b, h = d;
  for (int i = 1; i < 100000; ++i) {
    double an = -i * (i - a);
    b += 2;
    d = an * d + b;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1 / d;
    double step = d * c;
    h *= step;
    if (std::fabs(step - 1) < 1e-16) break;
  }
  return 1 - std::exp(ln_front) * h;
}

Interval clopper_pearson(int64_t k, int64_t n, double level) {
  if (n <= 0 || k < 0 || k > n || !(level > 0 && level < 1)) {
    throw InputError("clopper_pearson: expected 0 <= k <= n, n >= 1 and a level in (0, 1)");
  }
  const double alpha = 1 - level;
  Interval r;
  // lo: the p with P(X >= k | p) = alpha / 2, i.e. I_p(k, n - k + 1) = alpha / 2
  if (k > 0) r.lo = invert([&](double p) { return incomplete_beta(double(k), double(n - k + 1), p); }, alpha / 2);
  // hi: the p with P(X <= k | p) = alpha / 2, i.e. I_p(k + 1, n - k) = 1 - alpha / 2
  if (k < n)
    r.hi = invert([&](double p) { return incomplete_beta(double(k + 1), double(n - k), p); }, 1 - alpha / 2);
  else
    r.hi = 1;
  if (k == 0) r.hi = 1 - std::pow(alpha / 2, 1.0 / double(n));  // closed form
  return r;
}

Interval poisson_rate(int64_t k, double exposure, double level) {
  if (!(exposure > 0) || k < 0 || !(level > 0 && level < 1)) {
    throw InputError("poisson_rate: expected k >= 0, an exposure > 0 and a level in (0, 1)");
  }
  const double alpha = 1 - level;
  // the chi-square quantile chi2(q, 2a) / 2 is the gamma(a) quantile: P(a, x) = q
  auto gamma_quantile = [](double a, double q) {
    double hi = a + 10 * std::sqrt(a) + 50;
    while (incomplete_gamma(a, hi) < q) hi *= 2;
    double lo = 0;
    for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; ++it) {
      double mid = 0.5 * (lo + hi);
      if (incomplete_gamma(a, mid) >= q)
        hi = mid;
      else
        lo = mid;
    }
    return 0.5 * (lo + hi);
  };
  Interval r;
  if (k > 0) r.lo = gamma_quantile(double(k), alpha / 2) / exposure;
  r.hi = gamma_quantile(double(k + 1), 1 - alpha / 2) / exposure;
  return r;
}

}  // namespace airlane::core
