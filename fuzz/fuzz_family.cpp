// The generated-sector family file: JSON -> parse_family; an accepted family must round-trip and
// every sector drawn from it must be valid (through the scenario validator) and inside the family.
#include "core/generate.hpp"
#include "core/scenario.hpp"
#include "fuzz/common.hpp"

using namespace airlane;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  return fuzz_input([&] {
    core::Family f = core::parse_family(std::string(reinterpret_cast<const char*>(data), size), "fuzz-family.json");
    const std::string once = core::family_to_json(f);
    FUZZ_CHECK(core::family_to_json(core::parse_family(once, "round-trip.json")) == once, "family round trip");
    core::Scenario s = core::generate_scenario(f, size);
    core::Scenario back = core::parse_scenario(core::scenario_to_json(s), "generated.json");
    FUZZ_CHECK(core::family_violation(f, back).empty(), "generated sector inside its family");
  });
}
