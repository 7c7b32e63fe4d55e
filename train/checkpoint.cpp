#include "train/checkpoint.hpp"

#include <fmt/format.h>

#include <array>
#include <cstring>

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

void put_section(std::string& out, uint32_t tag, const void* data, std::size_t n) {
  uint64_t len = n;
  out.append(reinterpret_cast<const char*>(&tag), 4);
  out.append(reinterpret_cast<const char*>(&len), 8);
  out.append(static_cast<const char*>(data), n);
}

}  // namespace

nlohmann::json checkpoint_conf(const Checkpoint& ck, const std::string& path) {
  try {
    return nlohmann::json::parse(ck.conf_json);
  } catch (const std::exception&) {
    throw CheckpointError(path + ": corrupted configuration section");
  }
}

NetShape checkpoint_shape(const Checkpoint& ck, const std::string& path) {
  nlohmann::json conf = checkpoint_conf(ck, path);
  NetShape s;
  try {
    const auto& j = conf.at("shape");
    s.own = j.at("own");
    s.nb = j.at("nb");
    s.enc = j.at("enc");
    s.hidden = j.at("hidden");
    s.actions = j.at("actions");
  } catch (const std::exception&) {
    throw CheckpointError(path + ": configuration section lacks the network shape");
  }
  if (ParamLayout(s).total != ck.params.size()) throw CheckpointError(path + ": parameter count does not match the shape");
  return s;
}

uint32_t crc32(const void* data, std::size_t n, uint32_t crc) {
  const auto& t = crc_table();
  const auto* p = static_cast<const unsigned char*>(data);
  crc = ~crc;
  for (std::size_t i = 0; i < n; ++i) crc = t[(crc ^ p[i]) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

void save_checkpoint(const std::string& path, const Checkpoint& ck) {
  std::string payload;
  put_section(payload, kConf, ck.conf_json.data(), ck.conf_json.size());
  put_section(payload, kParm, ck.params.data(), ck.params.size() * 4);
  put_section(payload, kLive, ck.live_params.data(), ck.live_params.size() * 4);
  std::string adam(8, '\0');
  uint64_t t = uint64_t(ck.adam.t);
  std::memcpy(adam.data(), &t, 8);
  adam.append(reinterpret_cast<const char*>(ck.adam.m.data()), ck.adam.m.size() * 4);
  adam.append(reinterpret_cast<const char*>(ck.adam.v.data()), ck.adam.v.size() * 4);
  put_section(payload, kAdam, adam.data(), adam.size());
  put_section(payload, kEnvs, ck.env_state.data(), ck.env_state.size());
  std::string head(kMagic, 8);
  uint32_t version = kCheckpointVersion, crc = crc32(payload.data(), payload.size());
  uint64_t len = payload.size();
  head.append(reinterpret_cast<const char*>(&version), 4);
  head.append(reinterpret_cast<const char*>(&crc), 4);
  head.append(reinterpret_cast<const char*>(&len), 8);
  core::AtomicFile f(path);
  f.write(head);
  f.write(payload);
  f.commit();
}

Checkpoint load_checkpoint(const std::string& path) {
  std::string bytes;
  try {
    bytes = core::read_file(path);
  } catch (const core::IoError& e) {
    throw CheckpointError(e.what());
  }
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
      ck.conf_json.assign(d, n);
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
      ck.env_state.assign(d, n);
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
  return ck;
}

}  // namespace airlane::train
