// Golden hashes: a fixed rollout of case1 and case2 (seed, instances, steps, random actions) must
// hash to the committed values on every build (default, portable, scalar presets) and thread
// count. A change here means the simulator's results changed: update the values only on purpose,
// and say so in the commit.
#include <doctest/doctest.h>

#include <cstdlib>

#include "kernels/control.hpp"
#include "tests/helpers.hpp"

using namespace airlane;

namespace {

struct Golden {
  const char* scenario;
  uint64_t seed;
  int envs, steps;
  uint64_t hash;
  const char* uncertainty = "";  // patched over the scenario's block ("" = none)
};

// (the hashes cover every array and metric: they changed when the state gained each flight's fuel,
// advisories and schedule, with the trajectories unchanged: case1/case2 rule metrics at seed 2024 are
// as before to the last digit)
// 420 (case1) and 520 (case2) decision steps: every instance finishes its first episode and starts the next
// (auto-reset)
constexpr Golden kGolden[] = {
    {"case1", 2024, 37, 420, 0x1f9bbb8764ce920full},
    {"case2", 7, 21, 520, 0x93bdbf18115e81edull},
    // the uncertain world, every part on (its draws: Philox blocks through Box-Muller in libm)
    {"case1", 11, 19, 420, 0xd4d67ad934a0f796ull,
     R"({"position_sigma_nm": 0.3, "speed_sigma_kt": 6, "dropout": 0.05, "response_s": [6, 18], "ignore": 0.05,
         "uncooperative": 0.05, "wind_max_kt": [0, 60], "wind_change_s": [300, 1500]})"},
    // mixed fleets: per-slot types, fuel, per-pair minima (jets; helicopters and drones)
    {"case3-mixed", 5, 17, 560, 0x8bbbadd126e9ac55ull},
    {"uam", 3, 16, 1100, 0x7ad74603de1874e6ull},
};

uint64_t rollout_hash(const Golden& g, int threads, kernels::Impl impl) {
  core::Scenario sc = core::load_scenario(g.scenario);
  if (*g.uncertainty) sc = core::patch_uncertainty(sc, g.uncertainty, "golden");
  core::Sector sec = core::build_sector(sc);
  core::BatchState b;
  kernels::init_batch(b, sec, g.envs, g.seed);
  kernels::observe_all(b, sec, impl);
  core::AlignedVec<int32_t> a(b.n_lanes(), 1);
  for (int t = 0; t < g.steps; ++t) {
    kernels::random_actions(b, sec, a.data());
    kernels::step(b, sec, a.data(), impl, threads);
  }
  for (int e = 0; e < g.envs; ++e) REQUIRE(b.episode[e] >= 1);
  return core::hash_state(b);
}

}  // namespace

TEST_CASE("golden hash of fixed rollouts (case1, case2, uncertain, mixed fleets), 1 and 2 threads, scalar and SIMD") {
  for (const Golden& g : kGolden) {
    for (int threads : {1, 2}) {
      for (kernels::Impl impl : {kernels::Impl::kScalar, kernels::Impl::kSimd}) {
        uint64_t h = rollout_hash(g, threads, impl);
        INFO(fmt::format("{} threads {} {}: got 0x{:016x}", g.scenario, threads,
                         impl == kernels::Impl::kSimd ? "simd" : "scalar", h));
        CHECK(h == g.hash);
      }
    }
  }
}
