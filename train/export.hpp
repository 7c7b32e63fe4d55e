// Policy export in the safetensors format: PyTorch nn.Linear layout (weight [out, in], F32),
// tensors encoder.*, fc1.*, fc2.*, policy.*, value.*; metadata: ownship_size, neighbour_size,
// the observation scales and the scenario name.
#pragma once
#include <string>

namespace airlane::train {

void export_safetensors(const std::string& checkpoint, const std::string& out_path);

}  // namespace airlane::train
