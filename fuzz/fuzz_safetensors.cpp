// The exported-policy reader (--policy FILE.safetensors, airlane.Policy): bytes -> parse_safetensors;
// an accepted file's network must run on a batch (sanitizers watch every access). Its outputs may
// overflow for huge finite weights, so they are not checked.
#include "fuzz/common.hpp"
#include "train/export.hpp"
#include "train/policy.hpp"

using namespace airlane;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  return fuzz_input([&] {
    train::SafetensorsPolicy st =
        train::parse_safetensors(std::string(reinterpret_cast<const char*>(data), size), "fuzz.safetensors");
    if (st.shape.hidden > 512 || st.shape.enc > 512) return;  // valid, slow to run for every input
    train::Policy pol(st.shape, 1, train::NetImpl::kEigen);
    pol.params = st.params;
    train::MatX<float> x = train::MatX<float>::Constant(2, st.shape.inputs(), 0.5f), out(2, 4);
    pol.infer(x, 2, out);
  });
}
