// Policy export in the safetensors format: PyTorch nn.Linear layout (weight [out, in], F32),
// tensors encoder.*, fc1.*, fc2.*, policy.*, value.*; metadata: ownship_size, neighbour_size,
// the observation scales and the scenario name.
#pragma once
#include <string>
#include <vector>

#include "train/mlp.hpp"

namespace airlane::train {

void export_safetensors(const std::string& checkpoint, const std::string& out_path);

// an exported policy read back: the network shape its tensors give and the parameters in
// ParamLayout order (what a checkpoint's PARM holds), the scenario from the metadata
struct SafetensorsPolicy {
  NetShape shape;
  std::vector<float> params;
  std::string scenario_name, scenario_json;  // scenario_json "" in files written before it was added
};
// throws core::InputError naming `path` and what is wrong (header, a tensor, a value)
SafetensorsPolicy parse_safetensors(const std::string& bytes, const std::string& path);

}  // namespace airlane::train
