// mixed fleets in the kernels: fuel of a flight, per-pair separation minima, advisories, schedule
// and the cost terms of the reward, each for the scalar reference and the SIMD step
#include <doctest/doctest.h>

#include <cmath>

#include "kernels/control.hpp"
#include "kernels/runner.hpp"
#include "tests/helpers.hpp"

using namespace airlane;

namespace {

constexpr kernels::Impl kImpls[] = {kernels::Impl::kScalar, kernels::Impl::kSimd};

// one action for every slot, every step
class Constant : public kernels::Controller {
 public:
  explicit Constant(kernels::Action a) : a_(a) {}
  void act(const core::BatchState& b, const core::Sector&, int32_t* actions) override {
    for (std::size_t i = 0; i < b.n_lanes(); ++i) actions[i] = int32_t(a_);
  }

 private:
  kernels::Action a_;
};

core::Scenario one_route(const char* type) {
  core::Scenario s = test::make_scenario({{{0, 0}, {50, 0}}}, 1);
  s.routes[0].mix = {{type, 1.0}};
  return s;
}

std::vector<kernels::EpisodeRecord> fly(const core::Sector& sec, kernels::Action a, kernels::Impl impl) {
  Constant ctl(a);
  kernels::RunOptions ro;
  ro.envs = 1;
  ro.impl = impl;
  return kernels::run_episodes(sec, ctl, ro);
}

}  // namespace

TEST_CASE("fuel of a constant-speed flight equals the type's flow x the flight time") {
  for (const char* type : {"A320", "A333", "B744", "H135"}) {
    core::Sector sec = core::build_sector(one_route(type));
    const core::Kind& k = sec.kinds[0];
    const core::FuelModel& model = sec.scenario.fleet.types.at(type).fuel;
    for (kernels::Impl impl : kImpls) {
      auto rec = fly(sec, kernels::Action::kHold, impl);
      REQUIRE(rec.size() == 1);
      REQUIRE(rec[0].flights.size() == 1);
      const kernels::Flight& f = rec[0].flights[0];
      // held at its nominal cruise the whole way: flight time = whole sub-steps to cover 50 nm
      double tas = double(float(k.tas_init_kt));
      double flight_s = std::ceil(50.0 / tas * 3600.0 - 1e-6);
      INFO(type);
      CHECK(f.delay_s == doctest::Approx(flight_s - 50.0 / tas * 3600.0).epsilon(1e-3));
      CHECK(double(f.fuel_kg) == doctest::Approx(model.flow(tas) * flight_s).epsilon(1e-4));
      CHECK(rec[0].m.fuel_n == 1);
      CHECK(rec[0].m.fuel_kg_sum == doctest::Approx(double(f.fuel_kg)));
      CHECK(f.advisories == 0);
    }
  }
  // no fuel model: the drone's fuel is not reported
  core::Sector drone = core::build_sector(one_route("MRD"));
  CHECK_FALSE(drone.any_fuel);
  auto rec = fly(drone, kernels::Action::kHold, kernels::Impl::kSimd);
  CHECK(std::isnan(rec[0].flights[0].fuel_kg));
  CHECK(rec[0].m.fuel_n == 0);
}

TEST_CASE("schedule: an aircraft flown at maximum cruise is early, never late") {
  core::Sector sec = core::build_sector(one_route("A320"));
  for (kernels::Impl impl : kImpls) {
    auto rec = fly(sec, kernels::Action::kFast, impl);
    const core::EpisodeMetrics& m = rec[0].m;
    REQUIRE(m.delay_n == 1);
    CHECK(m.delay_sum_s < -30);  // 340 kt TAS to 454 kt over 50 nm: about a minute early
    CHECK(m.early_sum_s == doctest::Approx(-m.delay_sum_s));
    CHECK(m.late_sum_s == 0);
    CHECK(m.advisories == 1);  // one change of the command, at the first decision
  }
}

TEST_CASE("a pair is separated by its own minimum: drones 0.1 nm, a helicopter and a drone 0.3 nm") {
  for (const char* other : {"MRD", "H135"}) {
    core::Scenario s = test::make_scenario({{{-10, 0}, {10, 0}}, {{0, -10}, {0, 10}}});
    s.separation_nm = 0.3;
    s.routes[0].mix = {{"MRD", 1.0}};
    s.routes[1].mix = {{other, 1.0}};
    core::Sector sec = core::build_sector(s);
    const bool both_drones = std::string(other) == "MRD";
    for (kernels::Impl impl : kImpls) {
      for (double d : {0.15, 0.09}) {
        core::BatchState b;
        kernels::init_batch(b, sec, 1, 1);
        test::clear_traffic(b, sec);
        const int s0 = sec.routes[0].first_slot, s1 = sec.routes[1].first_slot;
        // both short of the crossing by d / sqrt(2): d apart
        double along = 10 - d / std::sqrt(2.0);
        test::add_aircraft(b, sec, s0, 0, along, 35);
        test::add_aircraft(b, sec, s1, 0, along, 35);
        for (int slot : {s0, s1}) {
          int k = sec.route_kinds[std::size_t(sec.slot_route[slot])][0].first;
          if (b.n_kind_rows) kernels::set_kind(b, sec, b.slot_index(slot, 0), k);
        }
        kernels::Block blk{0, b.n_env_pad};
        if (impl == kernels::Impl::kScalar)
          kernels::separation_scalar(b, sec, blk, nullptr);
        else
          kernels::separation_simd(b, sec, blk, nullptr);
        INFO(other << " at " << d << " nm");
        const bool los = d < (both_drones ? 0.1 : 0.3);
        CHECK(b.current[0].los_pairs == (los ? 1 : 0));
        // the closest distance in units of the pair's minimum (scenario separation_nm 0.3)
        float c2 = kernels::closest_d2(b, sec, s0, 0);
        double scale = 0.3 / (both_drones ? 0.1 : 0.3);
        CHECK(std::sqrt(double(c2)) == doctest::Approx(d * scale).epsilon(1e-5));
      }
    }
  }
}

TEST_CASE("advisories: each change of the command counts once; the cost terms charge it and the fuel") {
  for (kernels::Impl impl : kImpls) {
    core::Scenario s = one_route("A320");
    s.reward_per_advisory = 0.01;
    core::Sector sec = core::build_sector(s);
    core::BatchState b;
    kernels::init_batch(b, sec, 1, 1);
    kernels::observe_all(b, sec, impl);
    const std::size_t i = b.slot_index(sec.routes[0].first_slot, 0);
    REQUIRE(b.active[i] == 1.0f);
    // hold (none), slow (1), slow (none), fast (2), hold while accelerating (3), hold (none)
    const kernels::Action seq[] = {kernels::Action::kHold, kernels::Action::kSlow, kernels::Action::kSlow,
                                   kernels::Action::kFast, kernels::Action::kHold, kernels::Action::kHold};
    const float expect[] = {0, 1, 1, 2, 3, 3};
    for (int t = 0; t < 6; ++t) {
      test::step_all(b, sec, int(seq[t]), impl);
      CHECK(b.n_adv[i] == expect[t]);
      const bool issued = t == 0 ? false : expect[t] != expect[t - 1];
      // alone in the sector: the paper's reward is 0, so the step's reward is the advisory's cost
      CHECK(b.reward[i] == doctest::Approx(issued ? -0.01 : 0.0));
    }
    // per kg of fuel: the step's reward is minus the weight times the fuel burnt in it
    core::Scenario f = one_route("A320");
    f.reward_fuel_per_kg = 0.001;
    core::Sector fs = core::build_sector(f);
    core::BatchState c;
    kernels::init_batch(c, fs, 1, 1);
    kernels::observe_all(c, fs, impl);
    float before = c.fuel_kg[i];
    test::step_all(c, fs, int(kernels::Action::kHold), impl);
    CHECK(c.fuel_kg[i] > before);
    CHECK(c.reward[i] == doctest::Approx(-0.001 * double(c.fuel_kg[i] - before)).epsilon(1e-4));
  }
}

TEST_CASE("the fuel-excess term: nothing at the nominal cruise, the fuel beyond its per-nm burn elsewhere") {
  for (const char* type : {"A320", "B744"}) {
    core::Scenario s = one_route(type);
    s.reward_fuel_excess_per_kg = 0.01;
    core::Sector sec = core::build_sector(s);
    const core::FuelModel& model = sec.scenario.fleet.types.at(type).fuel;
    const double v0 = double(float(sec.kinds[0].tas_init_kt));
    const double per_nm0 = model.flow(v0) * 3600.0 / v0;  // kg per nm at the nominal cruise
    for (kernels::Impl impl : kImpls) {
      INFO(type);
      core::BatchState b;
      kernels::init_batch(b, sec, 1, 1);
      kernels::observe_all(b, sec, impl);
      const std::size_t i = b.slot_index(sec.routes[0].first_slot, 0);
      REQUIRE(b.active[i] == 1.0f);
      // held at the nominal cruise: the fuel burnt is the nominal's per nm x the distance, so ~0
      float fuel = b.fuel_kg[i], along = b.along[i];
      test::step_all(b, sec, int(kernels::Action::kHold), impl);
      const double held_kg = double(b.fuel_kg[i] - fuel);
      CHECK(held_kg > 0);
      CHECK(std::abs(double(b.reward[i])) < 0.01 * held_kg * 1e-3);
      // slowed step by step toward the minimum cruise: each step's reward is minus the weight times
      // the fuel beyond the nominal's per nm for the distance flown (the kernels' float fit against
      // the double one: within 1e-4 of the flow, so 3e-4 of the step's fuel)
      double excess = 0;
      for (int t = 0; t < 10; ++t) {
        fuel = b.fuel_kg[i], along = b.along[i];
        test::step_all(b, sec, int(kernels::Action::kSlow), impl);
        const double kg = double(b.fuel_kg[i] - fuel), nm = double(b.along[i] - along);
        excess = kg - per_nm0 * nm;
        CHECK(std::abs(double(b.reward[i]) + 0.01 * excess) <= 0.01 * 3e-4 * kg);
      }
      // 116 kt below the nominal cruise (10 steps at 0.97 kt/s), far below the least fuel per nm: a
      // charge, though it burns less per second than the nominal cruise (the plain term's saving)
      CHECK(b.tas[i] == doctest::Approx(v0 - 120 * double(sec.kinds[0].accel_kt_s)).epsilon(1e-3));
      CHECK(excess > 0.1 * held_kg);
      CHECK(double(b.fuel_kg[i] - fuel) < held_kg);
    }
  }
}

TEST_CASE("the rule flies each type's nominal cruise and slows to its own minimum") {
  core::Sector sec = core::build_sector(core::load_scenario("case1-mixed"));
  REQUIRE(sec.n_kind() == 5);
  core::BatchState b;
  kernels::init_batch(b, sec, 16, 3);
  for (int e = 0; e < b.n_env; ++e) {
    for (int s = 0; s < b.n_slot; ++s) {
      std::size_t i = b.slot_index(s, e);
      if (b.active[i] == 0.0f) continue;
      const core::Kind& k = sec.kinds[std::size_t(b.kind[i])];
      CHECK(b.tas_init[i] == float(k.tas_init_kt));
      CHECK(b.k_tas_min[i] == float(k.tas_min_kt));
      CHECK(b.k_dv[i] == float(k.accel_kt_s));
    }
  }
  test::step_all(b, sec, int(kernels::Action::kSlow));
  for (int e = 0; e < b.n_env; ++e) {
    for (int s = 0; s < b.n_slot; ++s) {
      std::size_t i = b.slot_index(s, e);
      if (b.active[i] != 0.0f && b.fresh[i] == 0.0f) CHECK(b.tas_cmd[i] == b.k_tas_min[i]);
    }
  }
}

TEST_CASE("type draws follow the route's mix") {
  core::Sector sec = core::build_sector(core::load_scenario("case1-mixed"));
  std::vector<int> count(std::size_t(sec.n_kind()), 0);
  Constant ctl(kernels::Action::kHold);
  kernels::RunOptions ro;
  ro.envs = 64;
  ro.episodes = 4;
  int total = 0;
  for (const auto& r : kernels::run_episodes(sec, ctl, ro)) {
    for (const kernels::Flight& f : r.flights) count[std::size_t(f.kind)]++, total++;
  }
  REQUIRE(total == 64 * 4 * 30);
  for (int k = 0; k < sec.n_kind(); ++k) {
    double p = 0;
    for (const auto& [name, q] : sec.scenario.routes[0].mix)
      if (name == sec.kinds[std::size_t(k)].type) p = q;
    INFO(sec.kinds[std::size_t(k)].type);
    // binomial: 7,680 draws, 4 sigma
    CHECK(std::fabs(double(count[std::size_t(k)]) / total - p) < 4 * std::sqrt(p * (1 - p) / total));
  }
}

TEST_CASE("observe_envelope: two own features, the type's cruise envelope; the rest of the observation as without") {
  core::Scenario plain = core::load_scenario("case1-mixed");
  core::Scenario with = plain;
  with.observe_envelope = true;
  const core::Sector sp = core::build_sector(plain), sw = core::build_sector(with);
  REQUIRE(sp.n_own == core::Sector::kOwnFeatures);
  REQUIRE(sw.n_own == core::Sector::kOwnFeatures + 2);
  CHECK(sw.n_obs == sp.n_obs + 2);
  for (auto impl : {kernels::Impl::kScalar, kernels::Impl::kSimd}) {
    core::BatchState a, b;
    kernels::init_batch(a, sp, 16, 5);
    kernels::init_batch(b, sw, 16, 5);
    core::AlignedVec<int32_t> act(a.n_lanes(), 1);
    for (int t = 0; t < 40; ++t) {
      kernels::random_actions(a, sp, act.data());
      kernels::step(a, sp, act.data(), impl, 1);
      kernels::step(b, sw, act.data(), impl, 1);
    }
    const std::size_t SP = a.n_lanes();
    const double mid = 0.5 * (sp.tas_max_kt + sp.tas_min_kt), half = 0.5 * (sp.tas_max_kt - sp.tas_min_kt);
    int checked = 0;
    for (std::size_t i = 0; i < SP; ++i) {
      for (int k = 0; k < core::Sector::kOwnFeatures; ++k) REQUIRE(b.obs[k * SP + i] == a.obs[k * SP + i]);
      for (int k = core::Sector::kOwnFeatures; k < sp.n_obs; ++k) REQUIRE(b.obs[(k + 2) * SP + i] == a.obs[k * SP + i]);
      const float lo = b.obs[core::Sector::kEnvMin * SP + i], hi = b.obs[core::Sector::kEnvMax * SP + i];
      if (b.active[i] == 0.0f) {
        CHECK(lo == 0.0f);
        CHECK(hi == 0.0f);
        continue;
      }
      CHECK(lo == doctest::Approx((b.k_tas_min[i] - mid) / half).epsilon(1e-5));
      CHECK(hi == doctest::Approx((b.k_tas_max[i] - mid) / half).epsilon(1e-5));
      CHECK(lo < hi);
      ++checked;
    }
    CHECK(checked > 50);
  }
}
