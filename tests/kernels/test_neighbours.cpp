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
  explicit Fixture(core::Observation obs = core::Observation::kPaper,
                   std::vector<std::vector<core::Point>> routes = {{{-56, 0}, {56, 0}}, {{0, -40}, {0, 75}}}) {
    core::Scenario s = make_scenario(routes, 40, 240);
    s.observation = obs;
    sec = core::build_sector(s);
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
    CHECK(f.obs(6 + 1, own) == float(3.0 / 10));                        // separation feature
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

// observation "timing": block k's slot 5 is min(t_own / 300 s, 2) - 1 (the ownship's time to the
// point the pair shares), slot 7 is clamp((t_own - t_neighbour) / 120 s, -1, 1): > 0, the
// neighbour gets there first
namespace {
float time_feat(double t_s) { return std::min(float(t_s / 300.0), 2.0f) - 1.0f; }
float gap_feat(double dt_s) { return std::max(std::min(float(dt_s / 120.0), 1.0f), -1.0f); }
}  // namespace

TEST_CASE("timing observation: a crossing pair's times to the intersection") {
  for (auto impl : {kernels::Impl::kScalar, kernels::Impl::kSimd}) {
    Fixture f(core::Observation::kTiming);
    int own = f.slot(0, 0), other = f.slot(1, 0);
    test::add_aircraft(f.b, f.sec, own, 0, 40, 400);    // 16 nm before I1 at 400 kt: 144 s
    test::add_aircraft(f.b, f.sec, other, 0, 30, 300);  // 10 nm before I1 at 300 kt: 120 s
    kernels::observe_all(f.b, f.sec, impl);
    REQUIRE(f.mask(0, own) == 1.0f);
    CHECK(f.obs(6 + 5, own) == doctest::Approx(time_feat(144)).epsilon(1e-5));
    CHECK(f.obs(6 + 7, own) == doctest::Approx(gap_feat(144 - 120)).epsilon(1e-5));
    CHECK(f.obs(6 + 5, other) == doctest::Approx(time_feat(120)).epsilon(1e-5));
    CHECK(f.obs(6 + 7, other) == doctest::Approx(gap_feat(120 - 144)).epsilon(1e-5));
    // the rest of the block is the paper's
    CHECK(f.obs(6 + 1, own) == float(3.0 / 10));
    CHECK(f.obs(6 + 2 + 0, own) == f.obs(0, other));
    // and the paper's observation keeps the neighbour's own features there
    Fixture p;
    test::add_aircraft(p.b, p.sec, own, 0, 40, 400);
    test::add_aircraft(p.b, p.sec, other, 0, 30, 300);
    kernels::observe_all(p.b, p.sec, impl);
    CHECK(p.obs(6 + 5, own) == p.obs(3, other));
    CHECK(p.obs(6 + 7, own) == p.obs(5, other));
    for (int k = 0; k < 6 + 8; ++k) {
      if (k != 6 + 5 && k != 6 + 7) CHECK(p.obs(k, own) == f.obs(k, own));
    }
  }
}

TEST_CASE("timing observation: on one route the point is the leading aircraft's place") {
  for (auto impl : {kernels::Impl::kScalar, kernels::Impl::kSimd}) {
    Fixture f(core::Observation::kTiming);
    int own = f.slot(0, 0), ahead = f.slot(0, 1), behind = f.slot(0, 2);
    test::add_aircraft(f.b, f.sec, own, 0, 50, 400);
    test::add_aircraft(f.b, f.sec, ahead, 0, 58, 400);   // 8 nm ahead: the ownship is there in 72 s
    test::add_aircraft(f.b, f.sec, behind, 0, 45, 300);  // 5 nm behind at 300 kt: there in 60 s
    kernels::observe_all(f.b, f.sec, impl);
    // block 0 is the closer one, behind; block 1 the one ahead
    CHECK(f.obs(6 + 5, own) == time_feat(0));
    CHECK(f.obs(6 + 7, own) == doctest::Approx(gap_feat(0 - 60)).epsilon(1e-5));
    CHECK(f.obs(6 + 8 + 5, own) == doctest::Approx(time_feat(72)).epsilon(1e-5));
    CHECK(f.obs(6 + 8 + 7, own) == doctest::Approx(gap_feat(72)).epsilon(1e-5));
  }
}

TEST_CASE("timing observation: merging routes meet at the merge point, then at the leader's place") {
  // T2 joins T1 at (0, 0): T1 reaches it at 56 nm, T2 at 50 nm
  std::vector<std::vector<core::Point>> routes = {{{-56, 0}, {56, 0}}, {{-40, -30}, {0, 0}, {56, 0}}};
  for (auto impl : {kernels::Impl::kScalar, kernels::Impl::kSimd}) {
    Fixture f(core::Observation::kTiming, routes);
    int own = f.slot(1, 0), other = f.slot(0, 0);
    test::add_aircraft(f.b, f.sec, own, 0, 40, 360);    // 10 nm before the merge: 100 s
    test::add_aircraft(f.b, f.sec, other, 0, 52, 360);  // 4 nm before it: 40 s
    kernels::observe_all(f.b, f.sec, impl);
    REQUIRE(f.mask(0, own) == 1.0f);
    CHECK(f.obs(6 + 5, own) == doctest::Approx(time_feat(100)).epsilon(1e-5));
    CHECK(f.obs(6 + 7, own) == doctest::Approx(gap_feat(100 - 40)).epsilon(1e-5));
    // T1's aircraft 4 nm past the merge: the ownship reaches its place in 14 nm (140 s)
    test::place(f.b, f.sec, other, 0, 60, 360);
    kernels::observe_all(f.b, f.sec, impl);
    CHECK(f.obs(6 + 5, own) == doctest::Approx(time_feat(140)).epsilon(1e-5));
    CHECK(f.obs(6 + 7, own) == gap_feat(140));  // clamped at 1
    CHECK(f.obs(6 + 5, other) == time_feat(0));
    CHECK(f.obs(6 + 7, other) == doctest::Approx(gap_feat(0 - 140)).epsilon(1e-5));
  }
}
