#include "train/checkpoint.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/io.hpp"

namespace airlane::train {

namespace {

constexpr char kMagic[8] = {'A', 'L', 'C', 'K', 'P', 'T', '\r', '\n'};
constexpr uint32_t kConf = 0x464E4F43, kParm = 0x4D524150, kAdam = 0x4D414441, kEnvs = 0x53564E45,
                   kLive = 0x4556494C;  // little-endian tags

const std::array<uint32_t, 256>& crc_table() {
  static const std::array<uint32_t, 256> t = [] {
    std::array<uint32_t, 256> tab{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      tab[i] = c;
    }
    return tab;
  }();
  return t;
}

// a whole number in [0, hi]: a float or an out-of-range value would convert with undefined behaviour
// (found by review of the fuzz harness: "iteration": 1e30); the caller names the field
int64_t whole(const nlohmann::json& v, int64_t hi) {
  if (!v.is_number_integer()) throw std::invalid_argument("not a whole number");
  if (v.is_number_unsigned() ? v.get<uint64_t>() > uint64_t(hi) : (v.get<int64_t>() < 0 || v.get<int64_t>() > hi)) {
    throw std::out_of_range("whole number out of range");
  }
  return v.get<int64_t>();
}

void put_section(std::string& out, uint32_t tag, const void* data, std::size_t n) {
  uint64_t len = n;
  out.append(reinterpret_cast<const char*>(&tag), 4);
  out.append(reinterpret_cast<const char*>(&len), 8);
  out.append(static_cast<const char*>(data), n);
}

}  // namespace

ObsScales ObsScales::of(const core::Sector& sec) {
  ObsScales o;
  o.route_nm = sec.max_route_nm;
  o.tas_min_kt = sec.tas_min_kt;
  o.tas_max_kt = sec.tas_max_kt;
  o.accel_kt_s = sec.scenario.accel_kt_s;
  return o;
}

nlohmann::json CheckpointMeta::to_json() const {
  const ObsScales& o = obs_scales;
  return {{"config", config_to_json(config)},
          {"scenario", scenario},
          {"shape",
           {{"encoder", encoder_name(shape.encoder)},
            {"own", shape.own},
            {"nb", shape.nb},
            {"enc", shape.enc},
            {"hidden", shape.hidden},
            {"actions", shape.actions},
            {"heads", shape.heads},
            {"head_dim", shape.head_dim},
            {"observation", core::observation_name(shape.observation)}}},
          {"iteration", iteration},
          {"best_score", best_score},
          {"elapsed_s", elapsed_s},
          {"seconds_to_best", seconds_to_best},
          {"agent_steps", agent_steps},
          {"obs_scales",
           {{"distance_nm", o.distance_nm},
            {"separation_nm", o.separation_nm},
            {"route_nm", o.route_nm},
            {"tas_min_kt", o.tas_min_kt},
            {"tas_max_kt", o.tas_max_kt},
            {"accel_kt_s", o.accel_kt_s},
            {"time_s", o.time_s},
            {"gap_s", o.gap_s}}}};
}

CheckpointMeta CheckpointMeta::from_json(const std::string& text, const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception&) {
    throw CheckpointError(path + ": corrupted configuration section");
  }
  CheckpointMeta m;
  const char* field = "config";
  try {
    m.config = TrainConfig{};  // the saved config is complete: every key, the whole scenario patch
    apply_config(m.config, j.at("config"), path + ": configuration section: config");
    field = "scenario";
    m.scenario = j.at("scenario");
    field = "shape";
    const auto& s = j.at("shape");
    m.shape.own = int(whole(s.at("own"), 1 << 20));
    m.shape.nb = int(whole(s.at("nb"), 1 << 20));
    m.shape.enc = int(whole(s.at("enc"), 1 << 20));
    m.shape.hidden = int(whole(s.at("hidden"), 1 << 20));
    m.shape.actions = int(whole(s.at("actions"), 1 << 20));
    // written before the attention encoder: the paper's
    m.shape.encoder =
        parse_encoder(s.value("encoder", std::string("paper")), path + ": configuration section: shape.encoder");
    m.shape.heads = int(whole(s.value("heads", nlohmann::json(2)), 1 << 20));
    m.shape.head_dim = int(whole(s.value("head_dim", nlohmann::json(16)), 1 << 20));
    // written before the timing observation: the paper's
    m.shape.observation = core::parse_observation(s.value("observation", std::string("paper")),
                                                  path + ": configuration section: shape.observation");
    std::string bad = shape_problem(m.shape);
    if (!bad.empty())
      throw CheckpointError(fmt::format("{}: configuration section: shape: {}; got {}", path, bad, s.dump()));
    field = "iteration";
    m.iteration = whole(j.at("iteration"), std::numeric_limits<int64_t>::max());
    field = "best_score";
    m.best_score = j.at("best_score");
    field = "elapsed_s";
    m.elapsed_s = j.at("elapsed_s");
    field = "seconds_to_best";
    m.seconds_to_best = j.at("seconds_to_best");
    field = "agent_steps";
    m.agent_steps = j.at("agent_steps");
    field = "obs_scales";
    const auto& o = j.at("obs_scales");
    m.obs_scales = {o.at("distance_nm"), o.at("separation_nm"), o.at("route_nm"), o.at("tas_min_kt"),
                    o.at("tas_max_kt"), o.at("accel_kt_s"),
                    // written before the timing observation: its scales were never used
                    o.value("time_s", core::Sector::kTimeScaleS), o.value("gap_s", core::Sector::kGapScaleS)};
  } catch (const core::InputError&) {
    throw;
  } catch (const std::exception&) {
    throw CheckpointError(fmt::format("{}: configuration section: {}: missing or malformed", path, field));
  }
  return m;
}

std::string shape_problem(const NetShape& h) {
  const int F = core::Sector::kNeighbourFeatures, N = core::Sector::kMaxNeighbours;
  const int own = core::Sector::kOwnFeatures, own_env = own + core::Sector::kEnvelopeFeatures;
  if ((h.own != own && h.own != own_env) || h.nb < F || h.nb % F || h.nb > N * F || h.actions != 3) {
    return fmt::format("expected own {} or {}, nb a multiple of {} up to {}, actions 3", own, own_env, F, N * F);
  }
  if (h.enc < 1 || h.enc > 4096 || h.hidden < 1 || h.hidden > 4096) return "expected enc and hidden in [1, 4096]";
  if (h.heads < 1 || h.heads > 64 || h.head_dim < 1 || h.head_dim > 512)
    return "expected heads in [1, 64], head_dim in [1, 512]";
  return "";
}

uint32_t crc32(const void* data, std::size_t n, uint32_t crc) {
  const auto& t = crc_table();
  const auto* p = static_cast<const unsigned char*>(data);
  crc = ~crc;
  for (std::size_t i = 0; i < n; ++i) crc = t[(crc ^ p[i]) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

void save_checkpoint(const std::string& path, const Checkpoint& ck) {
  std::string payload, conf = ck.meta.to_json().dump();
  put_section(payload, kConf, conf.data(), conf.size());
  put_section(payload, kParm, ck.params.data(), ck.params.size() * 4);
  put_section(payload, kLive, ck.live_params.data(), ck.live_params.size() * 4);
  std::string adam(8, '\0');
  uint64_t t = uint64_t(ck.adam.t);
  std::memcpy(adam.data(), &t, 8);
  adam.append(reinterpret_cast<const char*>(ck.adam.m.data()), ck.adam.m.size() * 4);
  adam.append(reinterpret_cast<const char*>(ck.adam.v.data()), ck.adam.v.size() * 4);
  put_section(payload, kAdam, adam.data(), adam.size());
  for (const auto& e : ck.env_states) put_section(payload, kEnvs, e.data(), e.size());
  std::string head(kMagic, 8);
  uint32_t version = kCheckpointVersion, crc = crc32(payload.data(), payload.size());
  uint64_t len = payload.size();
  head.append(reinterpret_cast<const char*>(&version), 4);
  head.append(reinterpret_cast<const char*>(&crc), 4);
  head.append(reinterpret_cast<const char*>(&len), 8);
  core::OutputFile f(path);
  f.write(head);
  f.write(payload);
  f.commit();
}

Checkpoint load_checkpoint(const std::string& path) { return parse_checkpoint(core::read_file(path), path); }

Checkpoint parse_checkpoint(const std::string& bytes, const std::string& path) {
  auto fail = [&](const std::string& what) { throw CheckpointError(fmt::format("{}: {}", path, what)); };
  if (bytes.size() < 24 || std::memcmp(bytes.data(), kMagic, 8) != 0) {
    if (bytes.size() >= 8 && std::memcmp(bytes.data(), kMagic, 8) == 0) fail("truncated header");
    fail("not an airlane checkpoint (bad magic)");
  }
  uint32_t version, crc;
  uint64_t len;
  std::memcpy(&version, bytes.data() + 8, 4);
  std::memcpy(&crc, bytes.data() + 12, 4);
  std::memcpy(&len, bytes.data() + 16, 8);
  if (version != kCheckpointVersion) {
    fail(fmt::format("checkpoint format version {}, this airlane reads version {}", version, kCheckpointVersion));
  }
  if (bytes.size() - 24 != len) {
    fail(fmt::format("truncated or padded: payload is {} bytes, the header says {}", bytes.size() - 24, len));
  }
  if (crc32(bytes.data() + 24, len) != crc) fail("CRC-32 mismatch: the file is corrupted");
  Checkpoint ck;
  std::size_t pos = 24;
  bool seen[5] = {false, false, false, false, false};
  while (pos < bytes.size()) {
    if (pos + 12 > bytes.size()) fail("corrupted section header");
    uint32_t tag;
    uint64_t n;
    std::memcpy(&tag, bytes.data() + pos, 4);
    std::memcpy(&n, bytes.data() + pos + 4, 8);
    pos += 12;
    if (n > bytes.size() - pos) fail("corrupted section length");
    const char* d = bytes.data() + pos;
    if (tag == kConf) {
      ck.meta = CheckpointMeta::from_json(std::string(d, n), path);
      seen[0] = true;
    } else if (tag == kParm) {
      if (n % 4) fail("corrupted parameter section");
      ck.params.resize(n / 4);
      std::memcpy(ck.params.data(), d, n);
      seen[1] = true;
    } else if (tag == kLive) {
      if (n % 4) fail("corrupted parameter section");
      ck.live_params.resize(n / 4);
      std::memcpy(ck.live_params.data(), d, n);
      seen[4] = true;
    } else if (tag == kAdam) {
      if (n < 8 || (n - 8) % 8) fail("corrupted optimiser section");
      uint64_t t;
      std::memcpy(&t, d, 8);
      std::size_t k = (n - 8) / 8;
      ck.adam.t = int64_t(t);
      ck.adam.m.resize(k);
      ck.adam.v.resize(k);
      std::memcpy(ck.adam.m.data(), d + 8, k * 4);
      std::memcpy(ck.adam.v.data(), d + 8 + k * 4, k * 4);
      seen[2] = true;
    } else if (tag == kEnvs) {
      ck.env_states.emplace_back(d, n);
      seen[3] = true;
    } else {
      fail(fmt::format("unknown section tag 0x{:08x}", tag));
    }
    pos += n;
  }
  if (!seen[0] || !seen[1] || !seen[2] || !seen[3] || !seen[4]) fail("missing section");
  if (ck.live_params.size() != ck.params.size() || ck.adam.m.size() != ck.params.size()) {
    fail("optimiser state does not match the parameters");
  }
  if (ParamLayout(ck.meta.shape).total != ck.params.size()) fail("parameter count does not match the shape");
  // a NaN or inf would only spread through every action: refuse it here, naming the tensor
  for (const auto* ps : {&ck.params, &ck.live_params}) {
    for (std::size_t k = 0; k < ps->size(); ++k) {
      if (std::isfinite((*ps)[k])) continue;
      for (const auto& t : ParamLayout(ck.meta.shape).tensors)
        if (k >= t.offset && k < t.offset + t.size())
          fail(fmt::format("{} parameter {} of {} is {}", ps == &ck.params ? "policy" : "optimiser", k - t.offset,
                           t.name, (*ps)[k]));
    }
  }
  return ck;
}

}  // namespace airlane::train
