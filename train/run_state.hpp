// A training run's saved state across ranks: each rank holds its block of a sector's simulator
// instances; a checkpoint holds the whole batch, as one process would save it, so a run resumes on
// any number of ranks (with the same shards). And the checks that a checkpoint belongs to the run
// resuming from it.
#pragma once
#include <string>

#include <nlohmann/json.hpp>

#include "core/batch.hpp"
#include "train/checkpoint.hpp"
#include "train/comm.hpp"

namespace airlane::train {

// where a rank's block lies in a sector's batch of `total` instances
struct BatchBlock {
  int total = 0, first = 0, count = 0;
};

// every rank's block of one sector joined into the whole batch, serialized (every rank calls it;
// rank 0 gets the bytes, the others an empty string); `shards` as the learner splits them
std::string gather_batch(const Comm& comm, const core::BatchState& mine, const core::Sector& sec,
                         const BatchBlock& block, int shards);
// this rank's block out of a saved whole batch; throws std::runtime_error on bytes that do not fit
void scatter_batch(const std::string& whole, core::BatchState& mine, const core::Sector& sec, const BatchBlock& block,
                   int ranks);

// what must match for `file` (a ckpt_last.bin) to continue this run; throws CheckpointError naming
// the file and what differs (the first scenario field, the envs/seed/shards, the network, the sectors)
struct RunIdentity {
  nlohmann::json scenario;  // the first sector's, as trained (patched)
  std::string scenario_name;
  int envs = 0, shards = 0;
  uint64_t seed = 0;
  NetShape shape;
  std::size_t n_params = 0, n_sectors = 0;
};
void check_resumable(const Checkpoint& ck, const RunIdentity& run, const std::string& file);

}  // namespace airlane::train
