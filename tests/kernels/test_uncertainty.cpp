// The uncertain world (core::Uncertainty): report errors with the sigmas asked for, held biases,
// dropout, pilot delays that shift the speed response by exactly the delay, ignored advisories and
// uncooperative aircraft that keep the commanded speed, wind that moves an aircraft by exactly its
// along-track component, and every bad block refused naming its field.
#include <doctest/doctest.h>

#include <cmath>

#include "core/io.hpp"
#include "kernels/control.hpp"
#include "tests/helpers.hpp"

using namespace airlane;

namespace {

core::Scenario with(const char* name, const std::string& u) {
  return core::patch_uncertainty(core::load_scenario(name), u, "test");
}

struct Moments {
  double n = 0, sum = 0, sum2 = 0;
  void add(double x) {
    n += 1;
    sum += x;
    sum2 += x * x;
  }
  double mean() const { return sum / n; }
  double sd() const { return std::sqrt(sum2 / n - mean() * mean()); }
};

// along-track, cross-track and speed errors of every report of every aircraft, over `steps`
struct ReportErrors {
  Moments along, cross, speed;
  double reports = 0, missing = 0;
};

ReportErrors collect(const core::Sector& sec, int envs, int steps, uint64_t seed) {
  core::BatchState b;
  kernels::init_batch(b, sec, envs, seed);
  kernels::observe_all(b, sec, kernels::Impl::kSimd);
  core::AlignedVec<int32_t> a(b.n_lanes(), 1);
  ReportErrors r;
  for (int t = 0; t < steps; ++t) {
    kernels::step(b, sec, a.data(), kernels::Impl::kSimd, 1);
    for (int s = 0; s < b.n_slot; ++s) {
      const core::RouteGeom& g = sec.routes[sec.slot_route[s]];
      for (int e = 0; e < envs; ++e) {
        std::size_t i = b.slot_index(s, e);
        if (b.active[i] == 0.0f) continue;
        r.reports += 1;
        if (b.rep_seen[i] == 0.0f) r.missing += 1;
        int k = kernels::leg_index(kernels::legs_f(g), b.along[i]);
        double dx = double(b.rep_x[i]) - b.x[i], dy = double(b.rep_y[i]) - b.y[i];
        r.along.add(double(b.rep_along[i]) - b.along[i]);
        r.cross.add(-dx * g.f_uy[k] + dy * g.f_ux[k]);
        r.speed.add(double(b.rep_tas[i]) - b.tas[i]);
      }
    }
  }
  return r;
}

}  // namespace

TEST_CASE("surveillance: report errors have the sigmas asked for, mean zero; dropout at its rate") {
  core::Sector sec =
      core::build_sector(with("case1", R"({"position_sigma_nm": 0.5, "speed_sigma_kt": 8, "dropout": 0.2})"));
  ReportErrors r = collect(sec, 64, 150, 3);
  REQUIRE(r.along.n > 50000);
  const double n = r.along.n;
  // 4 standard errors on the mean; the sample sd within 2 % of sigma (its standard error ~ 1/sqrt(2n) ~ 0.3 %)
  CHECK(std::fabs(r.along.mean()) < 4 * 0.5 / std::sqrt(n));
  CHECK(std::fabs(r.cross.mean()) < 4 * 0.5 / std::sqrt(n));
  CHECK(std::fabs(r.speed.mean()) < 4 * 8 / std::sqrt(n));
  CHECK(r.along.sd() == doctest::Approx(0.5).epsilon(0.02));
  CHECK(r.cross.sd() == doctest::Approx(0.5).epsilon(0.02));
  CHECK(r.speed.sd() == doctest::Approx(8.0).epsilon(0.02));
  double p = r.missing / r.reports;  // binomial: sd sqrt(0.16 / n)
  CHECK(std::fabs(p - 0.2) < 4 * std::sqrt(0.16 / r.reports));
}

TEST_CASE("surveillance: a held bias stays the same over a flight and differs between aircraft") {
  core::Sector sec = core::build_sector(with("case1", R"({"position_sigma_nm": 0.4, "bias": true})"));
  core::BatchState b;
  kernels::init_batch(b, sec, 16, 5);
  kernels::observe_all(b, sec, kernels::Impl::kScalar);
  core::AlignedVec<int32_t> a(b.n_lanes(), 1);
  std::size_t i = b.slot_index(0, 0);
  REQUIRE(b.active[i] == 1.0f);
  const float e0 = b.rep_along[i] - b.along[i];
  CHECK(e0 != 0.0f);
  CHECK(e0 == b.bias_along[i]);
  for (int t = 0; t < 20; ++t) {
    kernels::step(b, sec, a.data(), kernels::Impl::kScalar, 1);
    CHECK(b.rep_along[i] - b.along[i] == doctest::Approx(e0).epsilon(1e-4));
  }
  CHECK(b.bias_along[b.slot_index(0, 1)] != b.bias_along[i]);  // another instance's aircraft
  // the sample of many flights' biases has the sigma asked for
  Moments m;
  for (int e = 0; e < 16; ++e)
    for (int s = 0; s < b.n_slot; ++s)
      if (b.active[b.slot_index(s, e)] != 0.0f) m.add(b.bias_cross[b.slot_index(s, e)]);
  CHECK(m.n > 30);
  CHECK(m.sd() == doctest::Approx(0.4).epsilon(0.35));
}

TEST_CASE("surveillance changes the observation, never the truth: LOS, goals and the reward's closest distance") {
  core::Sector exact = core::build_sector(core::load_scenario("case1"));
  core::Sector noisy =
      core::build_sector(with("case1", R"({"position_sigma_nm": 2, "speed_sigma_kt": 20, "dropout": 0.3})"));
  core::BatchState a, b;
  kernels::init_batch(a, exact, 16, 8);
  kernels::init_batch(b, noisy, 16, 8);
  kernels::observe_all(a, exact, kernels::Impl::kSimd);
  kernels::observe_all(b, noisy, kernels::Impl::kSimd);
  core::AlignedVec<int32_t> act(a.n_lanes(), 1);
  bool obs_differs = false;
  for (int t = 0; t < 200; ++t) {
    kernels::random_actions(a, exact, act.data());
    kernels::step(a, exact, act.data(), kernels::Impl::kSimd, 1);
    kernels::step(b, noisy, act.data(), kernels::Impl::kSimd, 1);
    for (std::size_t i = 0; i < a.n_lanes(); ++i) {
      REQUIRE(a.x[i] == b.x[i]);
      REQUIRE(a.tas[i] == b.tas[i]);
      REQUIRE(a.los_step[i] == b.los_step[i]);
      REQUIRE(a.reward[i] == b.reward[i]);
      REQUIRE((a.closest[i] == b.closest[i] || (std::isinf(a.closest[i]) && std::isinf(b.closest[i]))));
    }
    for (std::size_t k = 0; k < a.obs.size(); ++k) obs_differs = obs_differs || a.obs[k] != b.obs[k];
  }
  CHECK(obs_differs);
  for (int e = 0; e < 16; ++e) CHECK(a.current[e].los_pairs == b.current[e].los_pairs);
}

namespace {

// one aircraft on a straight eastbound route, deciding every second; TAS after each second when it
// is told to slow to minimum cruise at t = 0 (and then keeps asking for it)
std::vector<float> slow_down_response(const std::string& u, int seconds) {
  core::Scenario s = test::make_scenario({{{-100, 0}, {300, 0}}}, 1);
  s.decision_interval_s = 1;
  s = core::patch_uncertainty(s, u, "test");
  core::Sector sec = core::build_sector(s);
  core::BatchState b;
  kernels::init_batch(b, sec, 1, 1);
  std::vector<float> tas;
  for (int t = 0; t < seconds; ++t) {
    test::step_all(b, sec, 0, kernels::Impl::kScalar);
    tas.push_back(b.tas[b.slot_index(0, 0)]);
  }
  return tas;
}

}  // namespace

TEST_CASE("pilots: a response delay of d s shifts the speed response by exactly d s") {
  const std::vector<float> now = slow_down_response("{}", 300);
  CHECK(now[0] == doctest::Approx(404.530 - 0.9719).epsilon(1e-4));  // decelerating from the first second
  for (int d : {6, 13, 36}) {
    const std::string u = fmt::format(R"({{"response_s": [{}, {}]}})", d, d);
    const std::vector<float> late = slow_down_response(u, 300);
    for (int t = 0; t < d; ++t) REQUIRE(late[t] == late[0]);           // still at the initial speed
    for (int t = 0; t + d < 300; ++t) REQUIRE(late[t + d] == now[t]);  // then the same response, d s later
  }
}

TEST_CASE("pilots: a newer advisory replaces one not yet applied") {
  // decisions every 12 s, a fixed 20 s delay: slow (t = 0), then fast (t = 12) before the first applies
  core::Scenario s = test::make_scenario({{{-100, 0}, {300, 0}}}, 1);
  core::Sector sec = core::build_sector(core::patch_uncertainty(s, R"({"response_s": [20, 20]})", "test"));
  core::BatchState b;
  kernels::init_batch(b, sec, 1, 1);
  std::size_t i = b.slot_index(0, 0);
  const float v0 = b.tas[i];
  test::step_all(b, sec, 0);
  CHECK(b.adv_tas[i] == float(sec.tas_min_kt));
  test::step_all(b, sec, 2);
  CHECK(b.tas[i] == v0);  // nothing applied yet
  CHECK(b.adv_tas[i] == float(sec.tas_max_kt));
  test::step_all(b, sec, 2);  // t = 24 .. 36: the fast advisory applies at t = 32
  CHECK(b.tas_cmd[i] == float(sec.tas_max_kt));
  CHECK(b.tas[i] > v0);
  CHECK(b.tas[i] == doctest::Approx(v0 + 4 * 0.9719).epsilon(1e-5));  // accelerating from t = 32: 4 s by t = 36
}

TEST_CASE("pilots: ignored advisories and uncooperative aircraft leave the commanded speed unchanged") {
  for (const char* u : {R"({"ignore": 1})", R"({"uncooperative": 1})"}) {
    core::Sector sec = core::build_sector(with("case1", u));
    core::BatchState b;
    kernels::init_batch(b, sec, 16, 2);
    core::AlignedVec<int32_t> a(b.n_lanes(), 0);  // everyone asked to slow down, every decision
    for (int t = 0; t < 60; ++t) {
      kernels::step(b, sec, a.data(), kernels::Impl::kSimd, 1);
      for (std::size_t i = 0; i < b.n_lanes(); ++i) {
        if (b.active[i] == 0.0f) continue;
        REQUIRE(b.tas_cmd[i] == b.tas_init[i]);
        REQUIRE(b.tas[i] == b.tas_init[i]);
      }
    }
  }
  // a fraction: about that share of aircraft never follow (uncooperative 0.3 over many flights)
  core::Sector sec = core::build_sector(with("case1", R"({"uncooperative": 0.3})"));
  core::BatchState b;
  kernels::init_batch(b, sec, 256, 4);
  double n = 0, unc = 0;
  for (std::size_t i = 0; i < b.n_lanes(); ++i) {
    if (b.active[i] == 0.0f) continue;
    n += 1;
    unc += b.uncoop[i];
  }
  CHECK(n == 256 * 3);
  CHECK(std::fabs(unc / n - 0.3) < 4 * std::sqrt(0.21 / n));
}

TEST_CASE("wind: ground speed is TAS plus exactly the along-track component, per route heading") {
  // an eastbound and a northbound route, holding speed: after one sub-step each has flown
  // (TAS + w . u) x dt along its route
  core::Scenario s = test::make_scenario({{{-100, 0}, {300, 0}}, {{50, -100}, {50, 300}}}, 2);
  s.decision_interval_s = 1;
  core::Sector sec = core::build_sector(core::patch_uncertainty(s, R"({"wind_max_kt": 150})", "test"));
  core::BatchState b;
  kernels::init_batch(b, sec, 32, 6);
  const float wx0 = b.wind_x[0], wy0 = b.wind_y[0];
  CHECK(std::hypot(wx0, wy0) <= 150.0f);
  CHECK(std::hypot(wx0, wy0) > 0.0f);
  std::vector<float> before(b.along.data(), b.along.data() + b.along.size());
  test::step_all(b, sec, 1);
  double speeds = 0;
  for (int e = 0; e < 32; ++e) {
    std::size_t i0 = b.slot_index(sec.routes[0].first_slot, e), i1 = b.slot_index(sec.routes[1].first_slot, e);
    const float tas = b.tas[i0];
    CHECK(b.along[i0] - before[i0] == doctest::Approx((tas + b.wind_x[e]) / 3600.0f).epsilon(1e-5));
    CHECK(b.along[i1] - before[i1] == doctest::Approx((tas + b.wind_y[e]) / 3600.0f).epsilon(1e-5));
    CHECK(b.tas[i0] == float(sec.tas_init_kt));  // the air speed is the pilot's, not the wind's
    speeds += std::hypot(b.wind_x[e], b.wind_y[e]);
  }
  CHECK(speeds / 32 == doctest::Approx(75).epsilon(0.3));  // uniform in [0, 150]
}

TEST_CASE("wind: one change mid-episode at its drawn time") {
  core::Scenario s = test::make_scenario({{{-100, 0}, {300, 0}}}, 1);
  core::Sector sec =
      core::build_sector(core::patch_uncertainty(s, R"({"wind_max_kt": 80, "wind_change_s": [60, 60]})", "test"));
  core::BatchState b;
  kernels::init_batch(b, sec, 16, 3);
  const float wx = b.wind_x[0], nx = b.wind_next_x[0];
  CHECK(b.wind_change_sub[0] == 60.0f);
  for (int t = 0; t < 5; ++t) test::step_all(b, sec, 1);  // t = 60
  CHECK(b.wind_x[0] == wx);
  test::step_all(b, sec, 1);
  CHECK(b.wind_x[0] == nx);
  CHECK(std::isinf(b.wind_change_sub[0]));
}

TEST_CASE("uncertain state survives serialize / deserialize; an exact scenario's state has no uncertainty arrays") {
  core::Sector sec = core::build_sector(with("case1", "realistic"));
  core::BatchState a, b;
  kernels::init_batch(a, sec, 20, 4);
  core::AlignedVec<int32_t> act(a.n_lanes(), 0);
  for (int t = 0; t < 50; ++t) kernels::step(a, sec, act.data(), kernels::Impl::kSimd, 1);
  kernels::init_batch(b, sec, 20, 99);
  core::deserialize_batch(b, core::serialize_batch(a));
  CHECK(core::first_difference(a, b) == "");
  core::BatchState c;
  kernels::init_batch(c, core::build_sector(core::load_scenario("case1")), 20, 4);
  CHECK(c.rep_x.size() == 0);
  CHECK(c.adv_due.size() == 0);
  CHECK(c.wind_x.size() == 0);
}

TEST_CASE("bad uncertainty blocks are refused naming the field") {
  auto error_of = [](const std::string& block) {
    std::string text = R"({"routes": [{"waypoints": [[0, 0], [50, 0]]}], "uncertainty": )" + block + "}";
    try {
      core::parse_scenario(text, "bad.json");
    } catch (const core::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK(error_of(R"({"sigma": 1})").find("bad.json: uncertainty.sigma: unknown field") == 0);
  CHECK(
      error_of(R"({"position_sigma_nm": -0.1})").find("uncertainty.position_sigma_nm: expected a number in [0, 10]") !=
      std::string::npos);
  CHECK(error_of(R"({"ignore": 1.5})").find("uncertainty.ignore") != std::string::npos);
  CHECK(error_of(R"({"dropout": [0.5, 0.2]})").find("uncertainty.dropout[1]") != std::string::npos);
  CHECK(error_of(R"({"response_s": [18, 6]})").find("uncertainty.response_s[1]: expected hi >= lo (18), got 6") !=
        std::string::npos);
  CHECK(error_of(R"({"response_s": [0, 601]})").find("uncertainty.response_s[1]") != std::string::npos);
  CHECK(error_of(R"({"wind_max_kt": 210})")
            .find("uncertainty.wind_max_kt: expected a wind below the slowest TAS (207.2 kt") != std::string::npos);
  CHECK(error_of(R"({"bias": 1})").find("uncertainty.bias: expected true or false") != std::string::npos);
  CHECK(error_of(R"([1])").find("uncertainty: expected an object") != std::string::npos);
  // the text forms of the CLI and the sweeps
  core::Scenario s = core::load_scenario("case1");
  CHECK_THROWS_WITH_AS(core::set_uncertainty(s, "ignore", "lots", "--sweep ignore"),
                       doctest::Contains("--sweep ignore: uncertainty.ignore: expected a number, lo:hi or true/false"),
                       core::InputError);
  CHECK_THROWS_WITH_AS(core::patch_uncertainty(s, "stormy", "--uncertainty"), doctest::Contains("named level"),
                       core::InputError);
  CHECK(core::set_uncertainty(s, "response_s", "24", "t").uncertainty.response_hi_s == 24);
  CHECK(core::set_uncertainty(s, "response_s", "24", "t").uncertainty.response_lo_s == 0);
  CHECK(core::set_uncertainty(s, "wind_max_kt", "0:50", "t").uncertainty.wind_max_kt.hi == 50);
  // a patch keeps what it does not name; a named level replaces the block
  core::Scenario r = core::patch_uncertainty(core::patch_uncertainty(s, "realistic", "t"), R"({"ignore": 0.2})", "t");
  CHECK(r.uncertainty.ignore.lo == 0.2);
  CHECK(r.uncertainty.position_sigma_nm.lo == 0.25);
  CHECK(r.uncertainty.response_lo_s == 6);
  CHECK(r.uncertainty.response_hi_s == 18);
  CHECK(!core::patch_uncertainty(r, "exact", "t").uncertainty.any());
  // and a scenario's block round-trips through its JSON
  core::Scenario back = core::parse_scenario(core::scenario_to_json(r), "round trip");
  CHECK(core::uncertainty_to_json(back.uncertainty) == core::uncertainty_to_json(r.uncertainty));
}
