#include "train/config.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "core/io.hpp"
#include "core/scenario.hpp"
#include "core/sector.hpp"

namespace airlane::train {

using nlohmann::json;

TrainConfig preset_config(const std::string& name) {
  TrainConfig c;
  c.preset = name;
  // "mlp": the paper's network and observation with airlane's wall-clock hyperparameters (the
  // default until issue 27; the Table 1 rows of docs/results were made with it)
  if (name == "mlp") return c;
  if (name == "paper") {
    // Brittain & Wei 2019 / the authors' code: lr 1e-4, gamma 0.99, clip 0.2, Monte-Carlo returns
    // (lambda = 1), advantages normalised, 8 epochs over all transitions of ~5 episodes, entropy 1e-4
    c.envs = 5;
    c.horizon = 400;
    c.update.epochs = 8;
    c.update.minibatch = 1 << 30;  // one minibatch: all transitions
    c.update.lambda = 1.0f;
    c.update.max_grad_norm = 1e9;
    c.update.adam.eps = 1e-7f;  // Keras' default
    c.lr = c.lr_final = 1e-4f;
    c.ent_coef = c.ent_final = 1e-4f;
    c.param_ema = 0;  // the weights as trained
    c.update.ppo.vf_coef = 0.5f;
    return c;
  }
  if (name == "timing" || name == "default") {
    // the best configuration measured across the built-in sectors, and so the default (issue 27):
    // attention over 8 neighbours, the timing observation, the delay term, bf16 products (fp32
    // where the CPU lacks bf16). "timing" is its name in the issue-11 results.
    c.encoder = "attention";
    c.neighbours = 8;
    c.observation = "timing";
    c.reward_delay_per_s = 0.001;
    c.precision = "bf16";
    return c;
  }
  throw core::InputError("--preset: unknown preset \"" + name + "\" (expected default, timing, mlp or paper)");
}

json config_to_json(const TrainConfig& c) {
  json j;
#define AIRLANE_PUT(key, member) j[#key] = c.member;
  AIRLANE_TRAIN_CONFIG_FIELDS(AIRLANE_PUT)
#undef AIRLANE_PUT
  return j;
}

namespace {

// v into field (a string, a boolean or a non-negative number, as the field's type says)
template <class F>
void read_field(F& field, const json& v, const std::string& source, const char* key) {
  auto bad = [&](const char* want) {
    return core::InputError(fmt::format("{}: {}: expected {}, got {}", source, key, want, v.dump()));
  };
  if constexpr (std::is_same_v<F, std::string>) {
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

void apply_config(TrainConfig& c, const json& j, const std::string& source) {
  if (!j.is_object()) throw core::InputError(source + ": (top level): expected a JSON object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    bool known = false;
#define AIRLANE_GET(key, member)                       \
  if (k == #key) {                                     \
    read_field(c.member, *it, source, #key);           \
    known = true;                                      \
  }
    AIRLANE_TRAIN_CONFIG_FIELDS(AIRLANE_GET)
#undef AIRLANE_GET
    if (!known) throw core::InputError(fmt::format("{}: {}: unknown field", source, k));
  }
  const auto& u = c.update;
  if (c.envs < 1 || c.horizon < 1 || u.epochs < 1 || u.minibatch < 1 || c.eval_episodes < 1 || c.eval_every < 1 ||
      c.save_every < 1) {
    throw core::InputError(source +
                           ": envs, horizon, epochs, minibatch, eval_episodes, eval_every, save_every: expected at least 1");
  }
  if (c.precision != "fp32" && c.precision != "bf16" && c.precision != "eigen") {
    throw core::InputError(fmt::format("{}: precision: expected fp32, bf16 or eigen, got \"{}\"", source, c.precision));
  }
  if (c.select != "mean" && c.select != "worst") {
    throw core::InputError(fmt::format("{}: select: expected mean or worst, got \"{}\"", source, c.select));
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
    throw core::InputError(fmt::format("{}: enc_dim, heads, head_dim: expected 1-4096, 1-64, 1-512, got {}, {}, {}", source,
                                       c.enc_dim, c.heads, c.head_dim));
  }
  if (c.neighbours > core::Sector::kMaxNeighbours) {
    throw core::InputError(fmt::format("{}: neighbours: expected 0 (the scenario's) to {}, got {}", source,
                                       core::Sector::kMaxNeighbours, c.neighbours));
  }
  if (!c.observation.empty()) core::parse_observation(c.observation, source + ": observation");
  if (!c.arrival_scales.empty()) core::parse_arrival_scales(c.arrival_scales, source + ": arrival_scales");
  if (!c.uncertainty.empty()) core::patch_uncertainty(core::Scenario{}, c.uncertainty, source + ": uncertainty");
  if (c.reward_los_nm < 0 || c.reward_los_nm > 1000) {
    throw core::InputError(fmt::format("{}: reward_los_nm: expected 0 (the scenario's) to 1000, got {}", source, c.reward_los_nm));
  }
  for (auto [key, v] : {std::pair{"reward_fuel_per_kg", c.reward_fuel_per_kg}, std::pair{"reward_per_advisory", c.reward_per_advisory}}) {
    if (!(v >= 0) || v > 10) throw core::InputError(fmt::format("{}: {}: expected 0 (the scenario's) to 10, got {}", source, key, v));
  }
  if (c.param_ema >= 1) {
    throw core::InputError(fmt::format("{}: param_ema: expected a decay below 1, got {}", source, c.param_ema));
  }
}

void apply_config_json(TrainConfig& c, const std::string& text, const std::string& source) {
  apply_config(c, core::parse_json(text, source), source);
}

}  // namespace airlane::train
