// the vectorized step equals the scalar reference bitwise, and results do not depend on the
// number of threads or the batch size
#include <doctest/doctest.h>

#include <cstring>
#include <vector>

#include "kernels/control.hpp"
#include "tests/helpers.hpp"

using namespace airlane;

namespace {

// runs `steps` decision steps of random actions on scalar and simd side by side, seed by seed,
// compared every `every` steps; whole episodes (auto-reset included) unless `partial`
void check_parity(const core::Scenario& s, int seeds, int envs, int steps, int every = 1, bool partial = false) {
  const std::string scenario = s.name + (s.observation == core::Observation::kTiming ? " (timing)" : "");
  core::Sector sec = core::build_sector(s);
  seeds = test::sanitized_seeds(seeds);
  for (int seed = 0; seed < seeds; ++seed) {
    core::BatchState sc, vc;
    kernels::init_batch(sc, sec, envs, uint64_t(seed));
    kernels::init_batch(vc, sec, envs, uint64_t(seed));
    kernels::observe_all(sc, sec, kernels::Impl::kScalar);
    kernels::observe_all(vc, sec, kernels::Impl::kSimd);
    core::AlignedVec<int32_t> a(sc.n_lanes(), 1);
    int episodes = 0;
    for (int t = 0; t < steps; ++t) {
      kernels::random_actions(sc, sec, a.data());
      kernels::step(sc, sec, a.data(), kernels::Impl::kScalar, 1);
      kernels::step(vc, sec, a.data(), kernels::Impl::kSimd, 1);
      for (int e = 0; e < envs; ++e) episodes += sc.episode_done[e];
      if ((t + 1) % every != 0 && t + 1 != steps) continue;
      std::string d = core::first_difference(sc, vc);
      if (!d.empty()) {
        FAIL_CHECK(scenario << " seed " << seed << " step " << t << ": " << d);
        return;
      }
    }
    CHECK(core::hash_state(sc) == core::hash_state(vc));
    if (!partial) CHECK(episodes >= envs);  // whole episodes, auto-reset included
  }
}

void check_parity(const char* name, int seeds, int envs, int steps) {
  check_parity(core::load_scenario(name), seeds, envs, steps);
}

core::Scenario timing(const char* name, int neighbours) {
  core::Scenario s = core::load_scenario(name);
  s.observation = core::Observation::kTiming;
  s.neighbours = neighbours;
  return s;
}

}  // namespace

TEST_CASE("scalar == simd, bitwise, over whole case1 episodes for 64 seeds") { check_parity("case1", 64, 16, 600); }
TEST_CASE("scalar == simd, bitwise, over whole case2 episodes for 64 seeds") { check_parity("case2", 64, 16, 600); }
// crossings, merges and crossings on a shared leg (case3), and a full neighbour list (case1-dense)
TEST_CASE("scalar == simd with the timing observation") {
  check_parity(timing("case3", 8), 16, 16, 600);
  check_parity(timing("case1-dense", 16), 16, 16, 600);
}

// within a step, observe skips the lane groups empty now and at the last observation (their rows
// are zeros): a full observation of the same state, every row written, finds the same bits
TEST_CASE("the step's observation equals a full observation of the same state") {
  const std::vector<core::Scenario> cases = {
      core::load_scenario("case1"), timing("case3", 8), core::load_scenario("uam"),
      core::patch_uncertainty(core::load_scenario("case1"), "realistic", "test")};
  for (const core::Scenario& s : cases) {
    core::Sector sec = core::build_sector(s);
    for (kernels::Impl impl : {kernels::Impl::kScalar, kernels::Impl::kSimd}) {
      INFO(s.name << (impl == kernels::Impl::kSimd ? " simd" : " scalar"));
      core::BatchState b;
      kernels::init_batch(b, sec, 16, 3);
      kernels::observe_all(b, sec, impl);
      core::AlignedVec<int32_t> a(b.n_lanes(), 1);
      int departed = 0;
      for (int t = 0; t < test::unless_sanitized(400, 100); ++t) {
        kernels::random_actions(b, sec, a.data());
        kernels::step(b, sec, a.data(), impl, 1);
        for (std::size_t i = 0; i < b.n_lanes(); ++i) departed += b.departed[i] == 1.0f;
        const core::AlignedVec<float> obs = b.obs, feat = b.feat, mask = b.nb_mask, nb = b.closest_nb;
        kernels::observe_all(b, sec, impl);
        auto same = [](const core::AlignedVec<float>& x, const core::AlignedVec<float>& y) {
          return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(float)) == 0;
        };
        REQUIRE(same(obs, b.obs));
        REQUIRE(same(feat, b.feat));
        REQUIRE(same(mask, b.nb_mask));
        REQUIRE(same(nb, b.closest_nb));
      }
      CHECK(departed > 16);  // slots emptied: the rows the step leaves unwritten were written before
    }
  }
}

TEST_CASE("scalar == simd with on_conflict = remove, closest over neighbours and the delay term") {
  core::Scenario s = core::load_scenario("case1-dense");
  s.on_conflict = core::OnConflict::kRemove;
  s.closest_over = core::ClosestOver::kNeighbours;
  s.reward_delay_per_s = 0.002;  // and the delay term, charged per sub-step and at departures
  core::Sector sec = core::build_sector(s);
  core::BatchState sc, vc;
  kernels::init_batch(sc, sec, 32, 77);
  kernels::init_batch(vc, sec, 32, 77);
  core::AlignedVec<int32_t> a(sc.n_lanes(), 1);
  int removed = 0;
  for (int t = 0; t < 400; ++t) {
    kernels::random_actions(sc, sec, a.data());
    kernels::step(sc, sec, a.data(), kernels::Impl::kScalar, 1);
    kernels::step(vc, sec, a.data(), kernels::Impl::kSimd, 1);
    REQUIRE(core::first_difference(sc, vc) == "");
    for (int e = 0; e < 32; ++e) removed += sc.episode_done[e] ? sc.finished[e].removed : 0;
  }
  CHECK(removed > 0);  // the removal path was exercised
}

// instance e of a 40-instance batch is the same sector on 1 and 2 threads and inside a 75-instance batch
void check_threads_and_batch(const core::Sector& sec, uint64_t seed) {
  auto run = [&](int envs, int threads, core::BatchState& b) {
    kernels::init_batch(b, sec, envs, seed);
    core::AlignedVec<int32_t> a(b.n_lanes(), 1);
    for (int t = 0; t < 300; ++t) {
      kernels::random_actions(b, sec, a.data());
      kernels::step(b, sec, a.data(), kernels::Impl::kSimd, threads);
    }
  };
  core::BatchState one, two, big;
  run(40, 1, one);
  run(40, 2, two);
  run(75, 2, big);  // a different batch size (and padding): instance e is the same sector
  CHECK(core::first_difference(one, two) == "");
  CHECK(core::hash_state(one) == core::hash_state(two));
  CHECK(core::first_difference(one, big, 40, 0) == "");
}

// mixed fleets: per-slot envelopes, fuel fits and pair minima, with the cost terms of the reward on;
// the low-altitude sector with every part of the uncertainty too
TEST_CASE("scalar == simd, bitwise, with mixed fleets") {
  core::Scenario jets = timing("case3-mixed", 8);
  jets.reward_fuel_per_kg = 1e-4;
  jets.reward_fuel_excess_per_kg = 1e-3;
  jets.reward_per_advisory = 0.01;
  jets.reward_delay_per_s = 0.001;
  check_parity(jets, 8, 16, 600);
  core::Scenario uam = core::patch_uncertainty(core::load_scenario("uam"), R"({"position_sigma_nm": 0.02,
      "speed_sigma_kt": 2, "dropout": 0.05, "response_s": [2, 6], "ignore": 0.05, "uncooperative": 0.05,
      "wind_max_kt": [0, 10], "wind_change_s": [300, 900]})",
                                               "test");
  uam.observe_envelope = true;  // and the type's envelope observed
  check_parity(uam, 4, 16, 1100);
}

// the dense sector (issue 31): 656 slots, about 270 aircraft in the air after the first 2,000 s
TEST_CASE("scalar == simd, bitwise, on the dense sector, full") {
  check_parity(timing("uam-dense", 8), 1, 4, test::unless_sanitized(700, 200), 50, true);
  core::BatchState b;
  core::Sector sec = core::build_sector(core::load_scenario("uam-dense"));
  kernels::init_batch(b, sec, 4, 1);
  core::AlignedVec<int32_t> a(b.n_lanes(), 1);
  for (int t = 0; t < 600; ++t) {
    kernels::random_actions(b, sec, a.data());
    kernels::step(b, sec, a.data(), kernels::Impl::kSimd, 1);
  }
  CHECK(b.n_active[0] > 240);  // it is the dense sector it claims to be
}

TEST_CASE("results do not depend on thread count or batch size") {
  check_threads_and_batch(core::build_sector(core::load_scenario("case1")), 123);
}

TEST_CASE("pair pruning by distance bound changes nothing") {
  // (uam-dense: parallel corridors 2.5 nm apart, so the observation skips most routes once full)
  for (const char* name : {"case1", "case1-dense", "case3", "uam-dense"}) {
    const bool dense = std::string(name) == "uam-dense";
    core::Sector pruned = core::build_sector(core::load_scenario(name));
    core::Sector full = pruned;
    full.prune_pairs = false;
    core::BatchState a, b;
    const int envs = test::unless_sanitized(dense ? 16 : 32, 4), steps = dense ? test::unless_sanitized(700, 200) : 500;
    kernels::init_batch(a, pruned, envs, 5);
    kernels::init_batch(b, full, envs, 5);
    core::AlignedVec<int32_t> act(a.n_lanes(), 1);
    for (int t = 0; t < steps; ++t) {
      kernels::random_actions(a, pruned, act.data());
      kernels::step(a, pruned, act.data(), kernels::Impl::kSimd, 1);
      kernels::step(b, full, act.data(), dense ? kernels::Impl::kSimd : kernels::Impl::kScalar, 1);
      if (dense && (t + 1) % 100 != 0) continue;
      REQUIRE(core::first_difference(a, b) == "");
    }
  }
}

// every part of the uncertain world on at once: fresh and held report errors, dropout, the
// ownship's own report, pilot delays, ignored advisories, uncooperative aircraft, wind with a change
TEST_CASE("scalar == simd, bitwise, with every part of the uncertainty on") {
  for (const char* u : {R"({"position_sigma_nm": 0.5, "speed_sigma_kt": 8, "dropout": 0.1, "response_s": [3, 20],
                          "ignore": 0.1, "uncooperative": 0.1, "wind_max_kt": 80, "wind_change_s": [600, 1800]})",
                        R"({"position_sigma_nm": [0, 1], "speed_sigma_kt": 5, "bias": true, "own": true,
                          "response_s": [0, 12], "ignore": [0, 0.3], "wind_max_kt": [0, 100]})"}) {
    for (const char* name : {"case1", "case3"}) {
      core::Scenario s = core::patch_uncertainty(core::load_scenario(name), u, "test");
      check_parity(s, 8, 16, 600);
      check_parity(core::patch_uncertainty(timing(name, 8), u, "test"), 4, 16, 600);  // and the timing observation
    }
  }
}

TEST_CASE("with uncertainty, results do not depend on thread count or batch size") {
  check_threads_and_batch(
      core::build_sector(core::patch_uncertainty(core::load_scenario("case1"), "realistic", "test")), 9);
}

// the neighbour grid (issue 31: per instance, ring by ring) lists the same neighbours, the same
// closest distances and the same near pairs as all pairs of slots: the whole state compared
// after every step, against the vectorized all-pairs step (equal to the scalar one: above)
void check_grid(const core::Scenario& s, int envs, int steps, uint64_t seed) {
  core::Sector pairs = core::build_sector(s);
  pairs.neighbour_grid = false;
  core::Sector grid = pairs;
  grid.neighbour_grid = true;
  core::BatchState a, b;
  kernels::init_batch(a, pairs, envs, seed);
  kernels::init_batch(b, grid, envs, seed);
  kernels::observe_all(a, pairs, kernels::Impl::kSimd);
  kernels::observe_all(b, grid, kernels::Impl::kScalar);
  REQUIRE(core::first_difference(a, b) == "");
  core::AlignedVec<int32_t> act(a.n_lanes(), 1);
  for (int t = 0; t < steps; ++t) {
    kernels::random_actions(a, pairs, act.data());
    kernels::step(a, pairs, act.data(), kernels::Impl::kSimd, 1);
    kernels::step(b, grid, act.data(), t % 2 ? kernels::Impl::kSimd : kernels::Impl::kScalar, 1);
    std::string d = core::first_difference(a, b);
    if (!d.empty()) {
      FAIL_CHECK(s.name << " step " << t << ": " << d);
      return;
    }
  }
  CHECK(core::hash_state(a) == core::hash_state(b));
}

TEST_CASE("the neighbour grid gives the same state as all pairs, bitwise") {
  check_grid(core::load_scenario("case1"), 16, 300, 3);
  check_grid(timing("case3", 8), 16, 300, 4);
  core::Scenario mixed = core::patch_uncertainty(timing("case3-mixed", 8), "realistic", "test");
  check_grid(mixed, 16, 300, 5);
  // surveillance with the ownship's own report and dropout: the seen grid and the live grid differ
  core::Scenario uam = core::patch_uncertainty(timing("uam", 8), R"({"position_sigma_nm": 0.05, "own": true,
      "speed_sigma_kt": 2, "dropout": 0.1, "response_s": [2, 6], "ignore": 0.05, "wind_max_kt": [0, 10]})",
                                               "test");
  check_grid(uam, 16, 400, 6);
  // full after 500 steps (~290 aircraft in the air); sanitized builds fly its first 150
  check_grid(timing("uam-dense", 3), 4, test::unless_sanitized(700, 150), 7);
}

TEST_CASE("the neighbour grid is on from kGridSlots slots") {
  CHECK_FALSE(core::build_sector(core::load_scenario("uam-dense")).neighbour_grid);  // 656 slots
  core::Scenario s = core::load_scenario("uam-dense");
  for (auto& r : s.routes) r.arrival.choices_s = {45, 60, 75};  // twice the traffic: more slots
  core::Sector big = core::build_sector(s);
  CHECK(big.n_slot >= core::Sector::kGridSlots);
  CHECK(big.neighbour_grid);
}
