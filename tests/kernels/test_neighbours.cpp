#include <doctest/doctest.h>

#include <cmath>

#include "tests/helpers.hpp"

using namespace airlane;
using airlane::test::make_scenario;

namespace {

struct Fixture {
  core::Sector sec;
  core::BatchState b;
  // case1's R1 (east, y = 0) and R3 (north, x = 0), crossing at I1 = (0, 0): R1 at 56, R3 at 40
  Fixture() {
    sec = core::build_sector(make_scenario({{{-56, 0}, {56, 0}}, {{0, -40}, {0, 75}}}, 40, 240));
    kernels::init_batch(b, sec, 1, 1);
    test::clear_traffic(b, sec);
  }
  int slot(int route, int k) const { return sec.routes[route].first_slot + k; }
  float obs(int f, int s) const { return b.obs[std::size_t(f) * b.n_lanes() + b.slot_index(s, 0)]; }
  float mask(int k, int s) const { return b.nb_mask[std::size_t(k) * b.n_lanes() + b.slot_index(s, 0)]; }
  // the neighbour distance feature of block k
  float nb_dist(int k, int s) const { return obs(6 + 8 * k, s); }
  static float dist_feat(double d) { return std::min(float(d) * float(1.0 / 20), 2.0f) - 1.0f; }
};

}  // namespace

TEST_CASE("a crossing aircraft is a neighbour until it passes the intersection") {
  for (auto impl : {kernels::Impl::kScalar, kernels::Impl::kSimd}) {
    Fixture f;
    int own = f.slot(0, 0), before = f.slot(1, 0), past = f.slot(1, 1);
    test::add_aircraft(f.b, f.sec, own, 0, 40, 400);     // (-16, 0)
    test::add_aircraft(f.b, f.sec, before, 0, 30, 400);  // (0, -10): before I1
    test::add_aircraft(f.b, f.sec, past, 0, 45, 400);    // (0, 5): past I1, though closer
    kernels::observe_all(f.b, f.sec, impl);
    CHECK(f.mask(0, own) == 1.0f);
    CHECK(f.mask(1, own) == 0.0f);
    CHECK(f.nb_dist(0, own) == Fixture::dist_feat(std::hypot(16.0, 10.0)));
    // the neighbour's own features follow its distance and separation features
    CHECK(f.obs(6 + 2 + 0, own) == f.obs(0, before));
    CHECK(f.obs(6 + 2 + 4, own) == f.obs(4, before));
    // once the ownship passes I1 too, the crossing traffic drops out
    f.b.along[f.b.slot_index(own, 0)] = 57;
    test::place(f.b, f.sec, own, 0, 57, 400);
    kernels::observe_all(f.b, f.sec, impl);
    CHECK(f.mask(0, own) == 0.0f);
  }
}

TEST_CASE("same-route aircraft ahead and behind stay, ordered by distance, padded with zeros") {
  for (auto impl : {kernels::Impl::kScalar, kernels::Impl::kSimd}) {
    Fixture f;
    int own = f.slot(0, 0);
    test::add_aircraft(f.b, f.sec, own, 0, 50, 400);
    test::add_aircraft(f.b, f.sec, f.slot(0, 1), 0, 58, 400);  // ahead, 8 nm, past I1 (same route: kept)
    test::add_aircraft(f.b, f.sec, f.slot(0, 2), 0, 45, 400);  // behind, 5 nm
    kernels::observe_all(f.b, f.sec, impl);
    CHECK(f.mask(0, own) == 1.0f);
    CHECK(f.mask(1, own) == 1.0f);
    CHECK(f.mask(2, own) == 0.0f);
    CHECK(f.nb_dist(0, own) == Fixture::dist_feat(5));
    CHECK(f.nb_dist(1, own) == Fixture::dist_feat(8));
    for (int k = 0; k < 8; ++k) CHECK(f.obs(6 + 16 + k, own) == 0.0f);  // block 2 is padding
    CHECK(f.obs(6 + 1, own) == float(3.0 / 10));                     // separation feature
  }
}

TEST_CASE("only the N closest of the allowed aircraft are kept") {
  Fixture f;
  int own = f.slot(0, 0);
  test::add_aircraft(f.b, f.sec, own, 0, 50, 400);
  double along[] = {80, 30, 62, 53, 44};  // distances 30, 20, 12, 3, 6
  for (int k = 0; k < 5; ++k) test::add_aircraft(f.b, f.sec, f.slot(0, k + 1), 0, along[k], 400);
  kernels::observe_all(f.b, f.sec, kernels::Impl::kSimd);
  CHECK(f.nb_dist(0, own) == Fixture::dist_feat(3));
  CHECK(f.nb_dist(1, own) == Fixture::dist_feat(6));
  CHECK(f.nb_dist(2, own) == Fixture::dist_feat(12));
}

TEST_CASE("own features are scaled as documented") {
  Fixture f;
  int own = f.slot(1, 0);  // R3, 115 nm: the longest route
  test::add_aircraft(f.b, f.sec, own, 0, 30, f.sec.tas_max_kt);
  kernels::observe_all(f.b, f.sec, kernels::Impl::kScalar);
  CHECK(f.obs(0, own) == doctest::Approx((115.0 - 30) / 115).epsilon(1e-6));  // to exit / longest route
  CHECK(f.obs(1, own) == doctest::Approx(1.0).epsilon(1e-6));                 // at max speed
  CHECK(f.obs(2, own) == 0.0f);                                               // not accelerating
  CHECK(f.obs(3, own) == doctest::Approx(10.0 / 115).epsilon(1e-5));          // I1 at 40
  CHECK(f.obs(4, own) == 1.0f);                                               // route 2 of 2
  CHECK(f.obs(5, own) == doctest::Approx(0.15).epsilon(1e-6));                // half of 3 nm / 10 nm
  // free slots observe nothing
  for (int k = 0; k < f.sec.n_obs; ++k) CHECK(f.obs(k, f.slot(0, 3)) == 0.0f);
}
