// exact intervals against known values (R's binom.test / poisson.test give the same digits)
#include <doctest/doctest.h>

#include <cmath>

#include "core/error.hpp"
#include "core/stats.hpp"

using namespace airlane;

TEST_CASE("Clopper-Pearson: 0 of n, k of n, n of n") {
  core::Interval z = core::clopper_pearson(0, 10);
  CHECK(z.lo == 0);
  CHECK(z.hi == doctest::Approx(1 - std::pow(0.025, 0.1)).epsilon(1e-12));
  CHECK(z.hi == doctest::Approx(0.3084971).epsilon(1e-6));
  core::Interval h = core::clopper_pearson(5, 10);
  CHECK(h.lo == doctest::Approx(0.1870860).epsilon(1e-6));
  CHECK(h.hi == doctest::Approx(0.8129140).epsilon(1e-6));
  core::Interval one = core::clopper_pearson(1, 100);
  CHECK(one.lo == doctest::Approx(0.0002531).epsilon(1e-3));
  CHECK(one.hi == doctest::Approx(0.0544593).epsilon(1e-5));
  core::Interval all = core::clopper_pearson(10, 10);
  CHECK(all.lo == doctest::Approx(0.6915029).epsilon(1e-6));
  CHECK(all.hi == 1);
  // a million trials, no event: the "rule of three" neighbourhood, 3.69 / n
  CHECK(core::clopper_pearson(0, 1000000).hi == doctest::Approx(3.688e-6).epsilon(1e-3));
  // many events: close to the normal approximation
  core::Interval big = core::clopper_pearson(50000, 1000000);
  CHECK(big.lo == doctest::Approx(0.05 - 1.96 * std::sqrt(0.05 * 0.95 / 1e6)).epsilon(2e-4));
  CHECK(big.hi == doctest::Approx(0.05 + 1.96 * std::sqrt(0.05 * 0.95 / 1e6)).epsilon(2e-4));
  CHECK_THROWS_AS(core::clopper_pearson(3, 2), core::InputError);
}

TEST_CASE("exact Poisson interval of a rate") {
  core::Interval z = core::poisson_rate(0, 1.0);
  CHECK(z.lo == 0);
  CHECK(z.hi == doctest::Approx(3.688879).epsilon(1e-6));  // -ln(0.025)
  core::Interval one = core::poisson_rate(1, 1.0);
  CHECK(one.lo == doctest::Approx(0.0253178).epsilon(1e-5));
  CHECK(one.hi == doctest::Approx(5.571643).epsilon(1e-6));
  core::Interval ten = core::poisson_rate(10, 2.0);  // per unit of exposure
  CHECK(ten.lo == doctest::Approx(4.795389 / 2).epsilon(1e-6));
  CHECK(ten.hi == doctest::Approx(18.390356 / 2).epsilon(1e-6));
  CHECK(core::incomplete_gamma(1.0, 2.0) == doctest::Approx(1 - std::exp(-2.0)).epsilon(1e-14));
  CHECK(core::incomplete_beta(1.0, 1.0, 0.3) == doctest::Approx(0.3).epsilon(1e-14));
}
