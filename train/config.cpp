#include "train/config.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/io.hpp"
#include "core/scenario.hpp"
#include "core/sector.hpp"
#include "kernels/control.hpp"

namespace airlane::train {

using nlohmann::json;

const char* preset_text(const char* name);  // presets.cpp, generated from experiments/NAME.json

TrainConfig preset_config(const std::string& name) {
  // "timing" is the default's name in the issue-11 results
  const char* text = preset_text(name == "timing" ? "default" : name.c_str());
  if (!text)
    throw core::InputError("--preset: unknown preset \"" + name + "\" (expected default, timing, mlp or paper)");
  // a preset is applied on the struct's defaults (the paper's network, airlane's hyperparameters)
  TrainConfig c;
  std::string file = "experiments/" + (name == "timing" ? std::string("default") : name) + ".json";
  apply_config(c, core::parse_json(text, file), file);
  c.preset = name;
  return c;
}

TrainConfig experiment_config(const json& file, const std::string& source) {
  if (!file.is_object()) throw core::InputError(source + ": (top level): expected a JSON object");
  std::string preset = "default";
  if (file.contains("preset")) {
    if (!file["preset"].is_string())
      throw core::InputError(source + ": preset: expected a string, got " + file["preset"].dump());
    preset = file["preset"];
  }
  TrainConfig c = preset_config(preset);
  apply_config(c, file, source);
  return c;
}

json config_to_json(const TrainConfig& c) {
  json j;
#define AIRLANE_PUT(key, member, help) j[#key] = c.member;
  AIRLANE_TRAIN_CONFIG_FIELDS(AIRLANE_PUT)
#undef AIRLANE_PUT
  return j;
}

const std::vector<ConfigKey>& config_keys() {
  static const std::vector<ConfigKey> keys = {
#define AIRLANE_KEY(key, member, help) {#key, help},
      AIRLANE_TRAIN_CONFIG_FIELDS(AIRLANE_KEY)
#undef AIRLANE_KEY
  };
  return keys;
}

namespace {

// v into field (a string, a boolean or a non-negative number, as the field's type says)
template <class F>
void read_field(F& field, const json& v, const std::string& source, const char* key) {
  auto bad = [&](const char* want) {
    return core::InputError(fmt::format("{}: {}: expected {}, got {}", source, key, want, v.dump()));
  };
  if constexpr (std::is_same_v<F, json>) {
    if (!v.is_object()) throw bad("a JSON object");
    field.merge_patch(v);  // RFC 7386: keys given replace, null removes, the others stay
  } else if constexpr (std::is_same_v<F, std::string>) {
    if (!v.is_string()) throw bad("a string");
    field = v.get<std::string>();
  } else if constexpr (std::is_same_v<F, bool>) {
    if (!v.is_boolean()) throw bad("a boolean");
    field = v.get<bool>();
  } else {
    if (!v.is_number()) throw bad("a number");
    double d = v.get<double>();
    if (!std::isfinite(d) || d < 0) throw bad("a non-negative number");
    if constexpr (std::is_integral_v<F>) {
      if (d != std::floor(d)) throw bad("a whole number");
      // 2^digits is the first value F cannot hold (exact in a double)
      if (d >= std::ldexp(1.0, std::numeric_limits<F>::digits)) {
        throw core::InputError(fmt::format("{}: {}: expected a whole number below 2^{}, got {}", source, key,
                                           std::numeric_limits<F>::digits, v.dump()));
      }
      field = v.is_number_unsigned() ? F(v.get<uint64_t>()) : F(v.get<int64_t>());
    } else {
      field = F(d);
    }
  }
}

}  // namespace

namespace {

// the keys of files written before issue 27 in today's terms: the selection's eval_every and
// eval_episodes (eval_episodes is the evaluation after training now), and the scenario overrides
// whose 0 meant "the scenario's" (now keys of scenario_patch; 0 removes the key from it)
json migrate_legacy(json j) {
  if (j.contains("eval_every")) {
    j["select_every"] = j["eval_every"];
    j.erase("eval_every");
    if (j.contains("eval_episodes")) {
      j["select_episodes"] = j["eval_episodes"];
      j.erase("eval_episodes");
    }
  }
  static const std::pair<const char*, json::json_pointer> overrides[] = {
      {"reward_delay_per_s", json::json_pointer("/reward/delay_per_s")},
      {"reward_los_nm", json::json_pointer("/reward/los_nm")},
      {"reward_fuel_per_kg", json::json_pointer("/reward/fuel_per_kg")},
      {"reward_per_advisory", json::json_pointer("/reward/per_advisory")},
      {"neighbours", json::json_pointer("/neighbours")},
      {"observation", json::json_pointer("/observation")}};
  for (const auto& [key, at] : overrides) {
    if (!j.contains(key)) continue;
    json v = j[key];
    j.erase(key);
    // 0 or "" meant the scenario's own value: the patch's key removed (null in a merge patch)
    if ((v.is_number() && v.get<double>() == 0) || (v.is_string() && v.get<std::string>().empty())) v = nullptr;
    json patch = json::object();
    patch[at] = v;
    if (j.contains("scenario_patch") && j["scenario_patch"].is_object()) patch.merge_patch(j["scenario_patch"]);
    j["scenario_patch"] = patch;
  }
  return j;
}

}  // namespace

void apply_config(TrainConfig& c, const json& given, const std::string& source) {
  if (!given.is_object()) throw core::InputError(source + ": (top level): expected a JSON object");
  const json j = migrate_legacy(given);
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    bool known = false;
#define AIRLANE_GET(key, member, help)       \
  if (k == #key) {                           \
    read_field(c.member, *it, source, #key); \
    known = true;                            \
  }
    AIRLANE_TRAIN_CONFIG_FIELDS(AIRLANE_GET)
#undef AIRLANE_GET
    if (!known) throw core::InputError(fmt::format("{}: {}: unknown field", source, k));
  }
  const auto& u = c.update;
  if (c.envs < 1 || c.horizon < 1 || u.epochs < 1 || u.minibatch < 1 || c.select_episodes < 1 || c.select_every < 1 ||
      c.save_every < 1) {
    throw core::InputError(
        source + ": envs, horizon, epochs, minibatch, select_episodes, select_every, save_every: expected at least 1");
  }
  parse_net_impl(c.precision, source + ": precision");
  if (c.select != "mean" && c.select != "worst") {
    throw core::InputError(fmt::format("{}: select: expected mean or worst, got \"{}\"", source, c.select));
  }
  if (c.select_tiebreak != "delay" && c.select_tiebreak != "fuel") {
    throw core::InputError(
        fmt::format("{}: select_tiebreak: expected delay or fuel, got \"{}\"", source, c.select_tiebreak));
  }
  if (!c.family.empty() && c.family != "generated") {
    throw core::InputError(fmt::format("{}: family: expected \"generated\" or \"\", got \"{}\"", source, c.family));
  }
  if (c.family_sectors < 1 || c.family_redraw < 1 || c.family_eval_sectors < 1) {
    throw core::InputError(source + ": family_sectors, family_redraw, family_eval_sectors: expected at least 1");
  }
  if (c.family_sectors > 256) {
    throw core::InputError(fmt::format("{}: family_sectors: expected at most 256, got {}", source, c.family_sectors));
  }
  if (c.shards < 1 || c.shards > 4096) {
    throw core::InputError(fmt::format("{}: shards: expected 1 to 4096, got {}", source, c.shards));
  }
  parse_encoder(c.encoder, source + ": encoder");
  if (c.enc_dim < 1 || c.enc_dim > 4096 || c.heads < 1 || c.heads > 64 || c.head_dim < 1 || c.head_dim > 512) {
    throw core::InputError(fmt::format("{}: enc_dim, heads, head_dim: expected 1-4096, 1-64, 1-512, got {}, {}, {}",
                                       source, c.enc_dim, c.heads, c.head_dim));
  }
  if (!c.arrival_scales.empty()) core::parse_arrival_scales(c.arrival_scales, source + ": arrival_scales");
  if (!c.uncertainty.empty()) core::patch_uncertainty(core::Scenario{}, c.uncertainty, source + ": uncertainty");
  if (!c.shield.empty()) kernels::parse_shield(c.shield, source + ": shield");  // as training_shield reads it
  if (c.param_ema >= 1) {
    throw core::InputError(fmt::format("{}: param_ema: expected a decay below 1, got {}", source, c.param_ema));
  }
}

std::optional<kernels::Shield> training_shield(const TrainConfig& cfg) {
  if (cfg.shield.empty()) return std::nullopt;
  return kernels::parse_shield(cfg.shield, "shield");
}

void apply_setting(TrainConfig& c, const std::string& key, const std::string& text, const std::string& source) {
  json v = json::parse(text, nullptr, false);
  if (v.is_discarded()) v = text;  // a bare word is a string
  json one;
  const std::string patch_prefix = "scenario_patch.";
  if (key.rfind(patch_prefix, 0) == 0 && key.size() > patch_prefix.size()) {
    // scenario_patch.reward.los_nm=4: one key of the patch
    std::string path = key.substr(patch_prefix.size() - 1);  // ".reward.los_nm"
    std::replace(path.begin(), path.end(), '.', '/');
    one["scenario_patch"] = json::object();
    one["scenario_patch"][json::json_pointer(path)] = v;
  } else {
    one[key] = v;
  }
  // a string key given a number-looking value (e.g. scenario=3) stays a string
  const json current = config_to_json(c);
  if (!v.is_string() && current.contains(key) && current[key].is_string()) one[key] = text;
  TrainConfig probe = c;
  apply_config(probe, one, source);
  c = std::move(probe);
}

void apply_config_json(TrainConfig& c, const std::string& text, const std::string& source) {
  apply_config(c, core::parse_json(text, source), source);
}

}  // namespace airlane::train
