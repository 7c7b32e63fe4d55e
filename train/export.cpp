#include "train/export.hpp"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>

#include "core/io.hpp"
#include "core/scenario.hpp"
#include "train/checkpoint.hpp"
#include "train/mlp.hpp"

namespace airlane::train {

namespace {

// the export order is PyTorch's module order
std::vector<const char*> export_order(Encoder e) {
  std::vector<const char*> names;
  if (e == Encoder::kAttention) {
    names = {"attn.embed.weight", "attn.embed.bias", "attn.query.weight",
             "attn.query.bias",   "attn.key.weight", "attn.value.weight"};
  } else {
    names = {"encoder.weight", "encoder.bias"};
  }
  for (const char* n : {"fc1.weight", "fc1.bias", "fc2.weight", "fc2.bias", "policy.weight", "policy.bias",
                        "value.weight", "value.bias"})
    names.push_back(n);
  return names;
}

}  // namespace

void export_safetensors(const std::string& checkpoint, const std::string& out_path) {
  Checkpoint ck = load_checkpoint(checkpoint);
  const CheckpointMeta& meta = ck.meta;
  const NetShape& s = meta.shape;
  ParamLayout layout(s);
  // offsets into the data block in export order
  nlohmann::json header;
  std::string data;
  for (const char* name : export_order(s.encoder)) {
    const auto& t = layout.get(name);
    nlohmann::json shape = t.cols == 1 ? nlohmann::json::array({t.rows}) : nlohmann::json::array({t.rows, t.cols});
    header[name] = {{"dtype", "F32"}, {"shape", shape}, {"data_offsets", {data.size(), data.size() + t.size() * 4}}};
    data.append(reinterpret_cast<const char*>(ck.params.data() + t.offset), t.size() * 4);
  }
  header["__metadata__"] = {{"format", "pt"},
                            {"ownship_size", std::to_string(s.own)},
                            {"neighbour_size", std::to_string(s.nb)},
                            {"encoder", encoder_name(s.encoder)},
                            {"heads", std::to_string(s.heads)},
                            {"head_dim", std::to_string(s.head_dim)},
                            {"observation", core::observation_name(s.observation)},
                            {"input_order", s.encoder == Encoder::kAttention
                                                ? "ownship, neighbours (8 features each, missing ones all zero); fc1 "
                                                  "takes [ownship, attention(ownship, neighbours)]"
                                                : "ownship, neighbours; fc1 takes [ownship, encoder(neighbours)]"},
                            {"observation_scales", meta.to_json()["obs_scales"].dump()},
                            {"scenario", meta.scenario_name()},
                            {"scenario_json", meta.scenario.dump()},
                            {"iteration", std::to_string(meta.iteration)}};
  std::string h = header.dump();
  while (h.size() % 8) h += ' ';
  uint64_t n = h.size();
  std::string out(reinterpret_cast<const char*>(&n), 8);
  out += h;
  out += data;
  core::write_file_atomic(out_path, out);
}

SafetensorsPolicy parse_safetensors(const std::string& bytes, const std::string& path) {
  auto fail = [&](const std::string& what) { return core::InputError(fmt::format("{}: {}", path, what)); };
  uint64_t n = 0;
  if (bytes.size() < 8) throw fail("not a safetensors file (shorter than its 8-byte header length)");
  std::memcpy(&n, bytes.data(), 8);
  if (n > bytes.size() - 8) throw fail(fmt::format("header length {} runs past the end of the file", n));
  nlohmann::json h;
  try {
    h = nlohmann::json::parse(bytes.begin() + 8, bytes.begin() + 8 + long(n));
  } catch (const std::exception&) {
    throw fail("the header is not JSON");
  }
  if (!h.is_object()) throw fail("the header is not a JSON object");
  const std::size_t data0 = 8 + n, data_size = bytes.size() - data0;
  // the tensor's dims as the file states them (a bias is 1-D: [rows])
  auto dims = [&](const char* name) {
    if (!h.contains(name)) throw fail(fmt::format("tensor {}: missing", name));
    const auto& t = h[name];
    // found by fuzz_safetensors: a dtype that is not a string threw a JSON type error
    if (!t.is_object() || !t.contains("dtype") || t["dtype"] != "F32")
      throw fail(fmt::format("tensor {}: expected dtype F32", name));
    const auto& sh = t.value("shape", nlohmann::json());
    if (!sh.is_array() || sh.empty() || sh.size() > 2)
      throw fail(fmt::format("tensor {}: expected a 1-D or 2-D shape", name));
    std::vector<int> d;
    for (const auto& x : sh) {
      if (!x.is_number_unsigned() || x.get<uint64_t>() < 1 || x.get<uint64_t>() > 65536)
        throw fail(fmt::format("tensor {}: shape: expected sizes in [1, 65536], got {}", name, sh.dump()));
      d.push_back(int(x.get<uint64_t>()));
    }
    return d;
  };
  const nlohmann::json meta =
      h.contains("__metadata__") && h["__metadata__"].is_object() ? h["__metadata__"] : nlohmann::json::object();
  // a whole number from the metadata (safetensors metadata values are strings)
  auto meta_int = [&](const char* key) {
    std::string v = meta.contains(key) && meta[key].is_string() ? meta[key].get<std::string>() : "";
    if (v.empty() || v.size() > 6 || v.find_first_not_of("0123456789") != std::string::npos)
      throw fail(fmt::format("__metadata__.{}: expected a whole number as a string, got {}", key,
                             meta.contains(key) ? meta[key].dump() : "nothing"));
    return std::stoi(v);
  };
  NetShape s;
  s.actions = 3;
  auto fc1 = dims("fc1.weight");
  if (fc1.size() != 2) throw fail("fc1.weight: expected 2-D");
  s.hidden = fc1[0];
  if (h.contains("attn.embed.weight")) {  // the attention encoder: N and the heads come from the metadata
    s.encoder = Encoder::kAttention;
    auto emb = dims("attn.embed.weight"), q = dims("attn.query.weight");
    if (emb.size() != 2 || q.size() != 2) throw fail("attn.embed.weight and attn.query.weight: expected 2-D");
    s.enc = emb[0];
    s.own = q[1];
    s.nb = meta_int("neighbour_size");
    s.heads = meta_int("heads");
    if (s.heads < 1 || q[0] % s.heads)
      throw fail(fmt::format("attn.query.weight: {} rows do not split into {} heads", q[0], s.heads));
    s.head_dim = q[0] / s.heads;
  } else {
    auto enc = dims("encoder.weight");
    if (enc.size() != 2) throw fail("encoder.weight: expected 2-D");
    s.enc = enc[0];
    s.nb = enc[1];
    s.own = fc1[1] - s.enc;
  }
  if (meta.contains("observation")) {  // exports written before the timing observation: the paper's
    if (!meta["observation"].is_string()) throw fail("__metadata__.observation: expected \"paper\" or \"timing\"");
    s.observation =
        core::parse_observation(meta["observation"].get<std::string>(), path + ": __metadata__.observation");
  }
  std::string bad = shape_problem(s);
  if (!bad.empty()) {
    throw fail(
        fmt::format("the tensors give a network of {} ownship + {} neighbour features, encoder {}, hidden {}: {}",
                    s.own, s.nb, s.enc, s.hidden, bad));
  }
  ParamLayout layout(s);
  SafetensorsPolicy out;
  out.shape = s;
  out.params.assign(layout.total, 0.0f);
  for (const char* name : export_order(s.encoder)) {
    const auto& t = layout.get(name);
    auto d = dims(name);
    bool ok = t.cols == 1 ? (d.size() == 1 && d[0] == t.rows) : (d.size() == 2 && d[0] == t.rows && d[1] == t.cols);
    if (!ok)
      throw fail(fmt::format("tensor {}: shape {}, expected [{}{}]", name, h[name]["shape"].dump(), t.rows,
                             t.cols == 1 ? "" : fmt::format(", {}", t.cols)));
    const auto& off = h[name].value("data_offsets", nlohmann::json());
    if (!off.is_array() || off.size() != 2 || !off[0].is_number_unsigned() || !off[1].is_number_unsigned())
      throw fail(fmt::format("tensor {}: data_offsets: expected [begin, end]", name));
    uint64_t b = off[0], e = off[1];
    if (b > e || e > data_size || e - b != t.size() * 4)
      throw fail(fmt::format("tensor {}: data_offsets [{}, {}]: expected {} bytes inside the {}-byte data block", name,
                             b, e, t.size() * 4, data_size));
    std::memcpy(out.params.data() + t.offset, bytes.data() + data0 + b, t.size() * 4);
    for (std::size_t k = 0; k < t.size(); ++k) {
      float v = out.params[t.offset + k];
      if (!std::isfinite(v)) throw fail(fmt::format("parameter {} of {} is {}", k, name, v));
    }
  }
  if (meta.contains("scenario") && meta["scenario"].is_string()) out.scenario_name = meta["scenario"];
  if (meta.contains("scenario_json") && meta["scenario_json"].is_string()) out.scenario_json = meta["scenario_json"];
  return out;
}

}  // namespace airlane::train
