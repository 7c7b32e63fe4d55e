// Checkpoints: a versioned binary file. Layout:
//   "ALCKPT\r\n" (8 bytes) | u32 version | u32 CRC-32 of the payload | u64 payload length | payload
//   payload = sections, each u32 tag | u64 length | bytes:
//     CONF  JSON: CheckpointMeta (train config, scenario, network shape, iteration, best score,
//           clocks, observation scales)
//     PARM  float32 parameters of the policy that acts, is evaluated and exported (train/mlp.hpp
//           layout): the weight average when the run averages (TrainConfig::param_ema)
//     LIVE  float32 parameters the optimiser works on (equal to PARM without averaging), for resume
//     ADAM  u64 step, float32 m, float32 v
//     ENVS  the batch simulator's full state (core::serialize_batch), one per sector trained on, for bit-exact resume
// Written atomically (temp file, fsync, rename). Every way a file can be wrong gets its own message.
#pragma once
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/sector.hpp"
#include "train/adam.hpp"
#include "train/config.hpp"
#include "train/mlp.hpp"

namespace airlane::train {

// a damaged or mismatched checkpoint is bad input (exit 2)
struct CheckpointError : core::InputError {
  using core::InputError::InputError;
};

// 3: the environment state holds every batch array (closest_nb added) and the metrics field by field
inline constexpr uint32_t kCheckpointVersion = 3;

// the scales the observation was built with (README, "Observation"), recorded for users of exports
struct ObsScales {
  double distance_nm = core::Sector::kDistScaleNm, separation_nm = core::Sector::kSepScaleNm;
  double route_nm = 0, tas_min_kt = 0, tas_max_kt = 0, accel_kt_s = 0;
  double time_s = core::Sector::kTimeScaleS, gap_s = core::Sector::kGapScaleS;  // the timing observation's
  static ObsScales of(const core::Sector& sec);
};

// the run metadata of the CONF section: written and read only here
struct CheckpointMeta {
  TrainConfig config;
  nlohmann::json scenario;  // the scenario trained on, as core::scenario_to_json writes it
  NetShape shape;
  int64_t iteration = 0;
  double best_score = -1e300, elapsed_s = 0, seconds_to_best = 0, agent_steps = 0;
  ObsScales obs_scales;

  std::string scenario_name() const { return scenario.value("name", std::string()); }
  nlohmann::json to_json() const;
  // throws CheckpointError naming `path` and the missing or malformed field
  static CheckpointMeta from_json(const std::string& text, const std::string& path);
};

struct Checkpoint {
  CheckpointMeta meta;             // CONF
  std::vector<float> params;       // PARM
  std::vector<float> live_params;  // LIVE
  AdamState adam;
  std::vector<std::string> env_states;  // one per sector trained on, in order
};

// why this airlane cannot build or feed a network of shape s ("" when it can)
std::string shape_problem(const NetShape& s);

uint32_t crc32(const void* data, std::size_t n, uint32_t crc = 0);
void save_checkpoint(const std::string& path, const Checkpoint& ck);
// throws CheckpointError for a damaged file (naming what is wrong), core::IoError if it cannot be read
Checkpoint load_checkpoint(const std::string& path);
// the same from the file's bytes; `path` names it in messages
Checkpoint parse_checkpoint(const std::string& bytes, const std::string& path);

}  // namespace airlane::train
