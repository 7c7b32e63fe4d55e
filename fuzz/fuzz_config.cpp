// The training-config loader (--config FILE, RUN/config.json): JSON -> apply_config; an accepted
// config must round-trip through config_to_json unchanged.
#include "fuzz/common.hpp"
#include "train/config.hpp"

using namespace airlane;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  return fuzz_input([&] {
    train::TrainConfig c = train::preset_config("default");
    train::apply_config_json(c, std::string(reinterpret_cast<const char*>(data), size), "fuzz-config.json");
    const std::string once = train::config_to_json(c).dump();
    train::TrainConfig d;  // a saved config is complete: read as a checkpoint reads it
    train::apply_config_json(d, once, "round-trip.json");
    FUZZ_CHECK(train::config_to_json(d).dump() == once, "config round trip");
  });
}
