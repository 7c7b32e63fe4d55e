// The checkpoint reader, every section: the input is tried as a whole file and, so that the fuzzer
// gets past the CRC, as a payload behind a valid header. An accepted checkpoint's simulator sections
// are restored into a batch built from its own scenario and configuration, as --resume does, and its
// policy flies one greedy episode of that scenario, as `airlane eval` does.
#include <cstring>

#include "core/batch.hpp"
#include "core/scenario.hpp"
#include "core/sector.hpp"
#include "fuzz/common.hpp"
#include "kernels/control.hpp"
#include "train/checkpoint.hpp"
#include "train/evaluate.hpp"
#include "train/policy.hpp"

using namespace airlane;

namespace {

void restore(const train::Checkpoint& ck) {
  core::Sector sec = core::build_sector(core::parse_scenario(ck.meta.scenario.dump(), "fuzz.ckpt: scenario"));
  if (ck.meta.config.envs > 64) return;  // valid, but too large to allocate for every input
  for (const std::string& e : ck.env_states) {
    core::BatchState b;
    kernels::init_batch(b, sec, ck.meta.config.envs, ck.meta.config.seed);
    core::deserialize_batch(b, e);
  }
  if (train::shape_for(sec).nb != ck.meta.shape.nb) return;  // the commands refuse this pairing
  train::Policy pol(ck.meta.shape, 1, train::NetImpl::kEigen);
  pol.params = ck.params;
  auto eps = train::evaluate_policy(sec, pol, 1, 2024, true, 1);
  FUZZ_CHECK(eps.size() == 1 && eps[0].m.goals <= eps[0].m.spawned, "one greedy episode");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string raw(reinterpret_cast<const char*>(data), size);
  fuzz_input([&] { restore(train::parse_checkpoint(raw, "fuzz.ckpt")); });
  return fuzz_input([&] {
    std::string file("ALCKPT\r\n", 8);
    uint32_t version = train::kCheckpointVersion, crc = train::crc32(raw.data(), raw.size());
    uint64_t len = raw.size();
    file.append(reinterpret_cast<const char*>(&version), 4);
    file.append(reinterpret_cast<const char*>(&crc), 4);
    file.append(reinterpret_cast<const char*>(&len), 8);
    restore(train::parse_checkpoint(file + raw, "fuzz.ckpt"));
  });
}
