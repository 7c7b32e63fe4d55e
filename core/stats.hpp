// Exact confidence intervals for rare events (airlane safety): Clopper-Pearson for k events in n
// trials, and the exact Poisson interval for k events in an exposure (flight hours).
#pragma once
#include <cstdint>

namespace airlane::core {

struct Interval {
  double lo = 0, hi = 0;
};

// the regularized incomplete beta function I_x(a, b), a, b > 0, x in [0, 1]
double incomplete_beta(double a, double b, double x);
// the regularized lower incomplete gamma function P(a, x), a > 0, x >= 0
double incomplete_gamma(double a, double x);

// Clopper-Pearson: the exact two-sided `level` interval of a binomial proportion, k of n
// (k = 0: lo = 0, hi = 1 - ((1 - level) / 2)^(1 / n))
Interval clopper_pearson(int64_t k, int64_t n, double level = 0.95);
// the exact two-sided interval of a Poisson rate: k events in `exposure` (chi-square quantiles
// chi2(a/2, 2k) / 2T and chi2(1 - a/2, 2k + 2) / 2T)
Interval poisson_rate(int64_t k, double exposure, double level = 0.95);

}  // namespace airlane::core
