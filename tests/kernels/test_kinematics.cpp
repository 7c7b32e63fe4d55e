#include <doctest/doctest.h>

#include <array>
#include <fstream>
#include <sstream>

#include "core/atmosphere.hpp"
#include "tests/helpers.hpp"

using namespace airlane;
using airlane::test::make_scenario;

TEST_CASE("constant-deceleration speed change matches the analytic solution") {
  for (auto impl : {kernels::Impl::kScalar, kernels::Impl::kSimd}) {
    core::Sector sec = core::build_sector(make_scenario({{{0, 0}, {1000, 0}}}));
    core::BatchState b;
    kernels::init_batch(b, sec, 1, 1);
    const double v0 = sec.tas_init_kt, vmin = sec.tas_min_kt, a = sec.scenario.accel_kt_s;
    const double t_star = (v0 - vmin) / a;  // ~203.4 s
    for (int k = 1; k <= 40; ++k) {
      test::step_all(b, sec, 0, impl);
      double t = 12.0 * k;
      double v = t < t_star ? v0 - a * t : vmin;
      double s_nm = t < t_star ? (v0 * t - 0.5 * a * t * t) / 3600
                               : (v0 * t_star - 0.5 * a * t_star * t_star + vmin * (t - t_star)) / 3600;
      CAPTURE(t);
      CHECK(b.tas[0] == doctest::Approx(v).epsilon(1e-5));  // float32 state, 1 s sub-steps
      CHECK(double(b.along[0]) == doctest::Approx(s_nm).epsilon(2e-5));
      CHECK(double(b.x[0]) == doctest::Approx(s_nm).epsilon(2e-5));
      CHECK(b.accel[0] == doctest::Approx(t < t_star ? -a : 0.0).epsilon(1e-5));
    }
  }
}

TEST_CASE("speed response follows BlueSky's B744 at FL250 (data/bluesky_speedresp_B744_FL250.csv)") {
  std::ifstream in(std::string(AIRLANE_SOURCE_DIR) + "/tests/data/bluesky_speedresp_B744_FL250.csv");
  REQUIRE(in.good());
  std::string line;
  std::getline(in, line);
  std::vector<std::array<double, 4>> rows;  // t, cmd cas, cas, tas
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::array<double, 4> r{};
    char comma;
    ss >> r[0] >> comma >> r[1] >> comma >> r[2] >> comma >> r[3];
    rows.push_back(r);
  }
  REQUIRE(rows.size() == 601);
  core::Sector sec = core::build_sector(make_scenario({{{0, 0}, {1000, 0}}}));
  core::BatchState b;
  kernels::init_batch(b, sec, 1, 1);
  CHECK(b.tas[0] == doctest::Approx(rows[0][3]).epsilon(1e-6));
  int checked = 0;
  for (int k = 1; k <= 50; ++k) {
    // commanded CAS 140 from t = 0, 349 from t = 300 s (the reference run)
    test::step_all(b, sec, 12 * (k - 1) < 300 ? 0 : 2);
    const auto& r = rows[std::size_t(12 * k)];
    CAPTURE(r[0]);
    CHECK(double(b.tas[0]) == doctest::Approx(r[3]).epsilon(5e-5));
    CHECK(core::tas_to_cas_kt(b.tas[0], 250) == doctest::Approx(r[2]).epsilon(5e-5));
    ++checked;
  }
  CHECK(checked == 50);
  // the published waypoints of the response (REFERENCE.md 4)
  CHECK(core::tas_to_cas_kt(rows[60][3], 250) == doctest::Approx(237.590).epsilon(1e-5));
}

TEST_CASE("the commanded speed is the envelope's end or the current speed") {
  core::Sector sec = core::build_sector(make_scenario({{{0, 0}, {1000, 0}}}));
  core::BatchState b;
  kernels::init_batch(b, sec, 1, 1);
  test::step_all(b, sec, 2);
  CHECK(b.tas_cmd[0] == float(sec.tas_max_kt));
  float v = b.tas[0];
  test::step_all(b, sec, 1);  // hold: the speed flown when the action was taken
  CHECK(b.tas_cmd[0] == v);
  CHECK(b.tas[0] == v);
  test::step_all(b, sec, 0);
  CHECK(b.tas_cmd[0] == float(sec.tas_min_kt));
}
