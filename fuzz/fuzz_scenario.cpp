// The scenario loader: JSON text -> parse_scenario (validation) -> build_sector. An accepted scenario
// must survive its own round trip (scenario_to_json -> parse_scenario gives the same file) and fly:
// 40 decision steps of one instance with random actions, the vectorized step equal to the scalar one.
#include "core/scenario.hpp"
#include "core/sector.hpp"
#include "fuzz/common.hpp"
#include "kernels/control.hpp"
#include "kernels/runner.hpp"

using namespace airlane;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  return fuzz_input([&] {
    core::Scenario s = core::parse_scenario(std::string(reinterpret_cast<const char*>(data), size), "fuzz.json");
    const std::string once = core::scenario_to_json(s);
    FUZZ_CHECK(core::scenario_to_json(core::parse_scenario(once, "round-trip.json")) == once, "scenario round trip");
    core::Sector sec = core::build_sector(s);
    // keep each input fast: long episodes of tiny sub-steps are valid, just slow to fly here
    if (s.decision_interval_s / s.substep_s > 60 || s.aircraft_per_episode > 60) return;
    core::BatchState a, b;
    kernels::init_batch(a, sec, 1, 11);
    kernels::init_batch(b, sec, 1, 11);
    core::AlignedVec<int32_t> act(a.n_lanes(), 1);
    for (int t = 0; t < 40; ++t) {
      kernels::random_actions(a, sec, act.data());
      kernels::step(a, sec, act.data(), kernels::Impl::kScalar, 1);
      kernels::step(b, sec, act.data(), kernels::Impl::kSimd, 1);
      FUZZ_CHECK(core::first_difference(a, b).empty(), "scalar == SIMD step");
    }
  });
}
