// Checkpoints: a versioned binary file. Layout:
//   "ALCKPT\r\n" (8 bytes) | u32 version | u32 CRC-32 of the payload | u64 payload length | payload
//   payload = sections, each u32 tag | u64 length | bytes:
//     CONF  JSON: train config, scenario, network shape, iteration, best score, clocks
//     PARM  float32 parameters of the policy that acts, is evaluated and exported (train/mlp.hpp
//           layout): the weight average when the run averages (TrainConfig::param_ema)
//     LIVE  float32 parameters the optimiser works on (equal to PARM without averaging), for resume
//     ADAM  u64 step, float32 m, float32 v
//     ENVS  the batch simulator's full state (core::serialize_batch), for bit-exact resume
// Written atomically (temp file, fsync, rename). Every way a file can be wrong gets its own message.
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "train/adam.hpp"
#include "train/mlp.hpp"

namespace airlane::train {

struct CheckpointError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

inline constexpr uint32_t kCheckpointVersion = 2;

struct Checkpoint {
  std::string conf_json;  // {"config": ..., "scenario": ..., "shape": ..., "iteration": ...}
  std::vector<float> params;       // PARM
  std::vector<float> live_params;  // LIVE
  AdamState adam;
  std::string env_state;
};

// the configuration section as JSON, and the network shape it records (checked against the
// parameter count); both throw CheckpointError naming `path`
nlohmann::json checkpoint_conf(const Checkpoint& ck, const std::string& path);
NetShape checkpoint_shape(const Checkpoint& ck, const std::string& path);

uint32_t crc32(const void* data, std::size_t n, uint32_t crc = 0);
void save_checkpoint(const std::string& path, const Checkpoint& ck);
Checkpoint load_checkpoint(const std::string& path);

}  // namespace airlane::train
