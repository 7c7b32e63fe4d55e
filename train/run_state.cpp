#include "train/run_state.hpp"

#include <fmt/format.h>

namespace airlane::train {

std::string gather_batch(const Comm& comm, const core::BatchState& mine, const core::Sector& sec,
                         const BatchBlock& block, int shards) {
  std::string bytes = core::serialize_batch(mine);
  if (comm.size() == 1) return bytes;
  std::vector<std::string> blocks = comm.allgather_bytes(bytes);
  if (!comm.root()) return {};
  core::BatchState whole, part;
  core::allocate_batch(whole, sec, block.total, mine.seed);
  for (int r = 0; r < comm.size(); ++r) {
    // rank r's block: the instances of its shards (block_lo, as the learner hands them out)
    int s0 = block_lo(shards, comm.size(), r), s1 = block_lo(shards, comm.size(), r + 1);
    int first = block_lo(block.total, shards, s0), count = block_lo(block.total, shards, s1) - first;
    core::allocate_batch(part, sec, count, mine.seed, first);
    core::deserialize_batch(part, blocks[std::size_t(r)]);
    core::copy_instances(part, 0, whole, first, count);
  }
  return core::serialize_batch(whole);
}

void scatter_batch(const std::string& whole, core::BatchState& mine, const core::Sector& sec, const BatchBlock& block,
                   int ranks) {
  if (ranks == 1) {  // the whole batch is this process's (padding lanes included, as saved)
    core::deserialize_batch(mine, whole);
    return;
  }
  core::BatchState all;
  core::allocate_batch(all, sec, block.total, mine.seed);
  core::deserialize_batch(all, whole);
  core::copy_instances(all, block.first, mine, 0, block.count);
}

void check_resumable(const Checkpoint& ck, const RunIdentity& run, const std::string& file) {
  const CheckpointMeta& m = ck.meta;
  if (m.scenario != run.scenario) {
    // name the first field that differs (the sector, or what the settings patch into it: the
    // observation, neighbours, reward, uncertainty)
    std::string field;
    for (auto it = run.scenario.begin(); it != run.scenario.end() && field.empty(); ++it) {
      if (!m.scenario.contains(it.key()) || m.scenario[it.key()] != it.value()) field = it.key();
    }
    if (field.empty()) field = "(a field this run does not have)";
    throw CheckpointError(
        fmt::format("{}: trained on scenario \"{}\", but this run asks for \"{}\" ({} differs: the "
                    "preset or settings must be those of the run)",
                    file, m.scenario_name(), run.scenario_name, field));
  }
  if (m.config.envs != run.envs || m.config.seed != run.seed || m.config.shards != run.shards) {
    throw CheckpointError(fmt::format("{}: saved with --envs {} --seed {} --shards {}; resume with the same", file,
                                      m.config.envs, m.config.seed, m.config.shards));
  }
  if (!m.shape.same_weights(run.shape) || m.shape.nb != run.shape.nb || ck.params.size() != run.n_params) {
    throw CheckpointError(
        fmt::format("{}: its network is {}; this run asks for {}", file, m.shape.describe(), run.shape.describe()));
  }
  if (ck.env_states.size() != run.n_sectors) {
    throw CheckpointError(fmt::format("{}: holds {} sectors' simulators, this run trains on {}", file,
                                      ck.env_states.size(), run.n_sectors));
  }
}

}  // namespace airlane::train
