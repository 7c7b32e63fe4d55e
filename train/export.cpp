#include "train/export.hpp"

#include <nlohmann/json.hpp>

#include "core/io.hpp"
#include "train/checkpoint.hpp"
#include "train/mlp.hpp"

namespace airlane::train {

void export_safetensors(const std::string& checkpoint, const std::string& out_path) {
  Checkpoint ck = load_checkpoint(checkpoint);
  const CheckpointMeta& meta = ck.meta;
  const NetShape& s = meta.shape;
  ParamLayout layout(s);
  // the export order is PyTorch's module order; offsets into the data block in that order
  const char* order[] = {"encoder.weight", "encoder.bias", "fc1.weight", "fc1.bias", "fc2.weight",
                         "fc2.bias",       "policy.weight", "policy.bias", "value.weight", "value.bias"};
  nlohmann::json header;
  std::string data;
  for (const char* name : order) {
    const auto& t = layout.get(name);
    nlohmann::json shape = t.cols == 1 ? nlohmann::json::array({t.rows}) : nlohmann::json::array({t.rows, t.cols});
    header[name] = {{"dtype", "F32"}, {"shape", shape}, {"data_offsets", {data.size(), data.size() + t.size() * 4}}};
    data.append(reinterpret_cast<const char*>(ck.params.data() + t.offset), t.size() * 4);
  }
  header["__metadata__"] = {{"format", "pt"},
                            {"ownship_size", std::to_string(s.own)},
                            {"neighbour_size", std::to_string(s.nb)},
                            {"input_order", "ownship, neighbours; fc1 takes [ownship, encoder(neighbours)]"},
                            {"observation_scales", meta.to_json()["obs_scales"].dump()},
                            {"scenario", meta.scenario_name()},
                            {"iteration", std::to_string(meta.iteration)}};
  std::string h = header.dump();
  while (h.size() % 8) h += ' ';
  uint64_t n = h.size();
  std::string out(reinterpret_cast<const char*>(&n), 8);
  out += h;
  out += data;
  core::write_file_atomic(out_path, out);
}

}  // namespace airlane::train
