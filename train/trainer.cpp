#include "train/trainer.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <type_traits>

#include "core/generate.hpp"
#include "core/io.hpp"
#include "core/scenario.hpp"
#include "core/signals.hpp"
#include "core/threads.hpp"
#include "train/checkpoint.hpp"
#include "train/comm.hpp"
#include "train/evaluate.hpp"
#include "train/learner.hpp"
#include "train/rollout.hpp"
#include "train/run_state.hpp"
#include "train/runlog.hpp"

namespace airlane::train {

void average_params(std::vector<float>& avg, const std::vector<float>& live, float ema, int64_t it) {
  float d = std::min(ema, float(1 + it) / float(10 + it));
  for (std::size_t k = 0; k < avg.size(); ++k) avg[k] = d * avg[k] + (1.0f - d) * live[k];
}

const char* build_version();  // `git describe --always --dirty --tags` at build time (cmake/version.cmake)

namespace {

// schedules run on the iteration count, never on the clock, so a resumed run equals an uninterrupted one
float anneal(float from, float to, int64_t it, int64_t n) {
  double f = n > 0 ? std::min(1.0, double(it) / double(n)) : 1.0;
  return float(from + (to - from) * f);
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// sector instances per sector when n sectors train together
int track_envs(const TrainConfig& cfg, std::size_t n) { return n == 1 ? cfg.envs : std::max(8, cfg.envs / int(n)); }

// one sector trained on: its scenario, the derived sector, this process's block of its `total`
// simulator instances (the learner's shards [s0, s0 + ns) of `shards`) and their rollout
struct Track {
  core::Scenario scenario;
  core::Sector sec;
  BatchBlock block;
  Collector col;
  Rollout ro;
  Track(core::Scenario s, int envs, uint64_t seed, int shards, int s0, int ns)
      : scenario(std::move(s)),
        sec(core::build_sector(scenario)),
        block{envs, block_lo(envs, shards, s0), block_lo(envs, shards, s0 + ns) - block_lo(envs, shards, s0)},
        col(sec, block.count, seed, kernels::Impl::kSimd, Placement{block.first, envs, shards}) {}
};

// FinishedEpisode records travel between ranks as bytes
static_assert(std::is_trivially_copyable_v<FinishedEpisode>);

class Trainer {
 public:
  Trainer(const TrainConfig& cfg, const std::string& out, bool quiet)
      : cfg_(cfg),
        out_(out),
        quiet_(quiet),
        scenarios_(training_scenarios(cfg, 0)),
        shards_(std::min(cfg.shards, track_envs(cfg, scenarios_.size()))),
        shape_(shape_for(core::build_sector(scenarios_[0]), cfg)),
        pol_(shape_, cfg.threads, runnable(parse_net_impl(cfg.precision))),
        avg_(shape_, cfg.threads, pol_.impl()),
        learner_(pol_, cfg.seed, check_shards(shards_)) {
    build_tracks(0);
    if (cfg.family == "generated") {
      core::Family f = training_family(cfg);
      for (int j = 0; j < cfg.family_eval_sectors; ++j) {
        select_.push_back(
            core::build_sector(as_trained(core::generate_scenario(f, core::kFamilySelectSeed + uint64_t(j)), cfg)));
      }
    }
    init_params(shape_, pol_.params.data(), cfg.seed);
    if (!cfg.init.empty()) warm_start(cfg.init);
    avg_.params = pol_.params;
  }

  void resume();
  TrainResult run();
  // every rank needs a shard of its own
  int check_shards(int shards) const {
    if (shards < comm_.size()) {
      throw core::InputError(
          fmt::format("shards: {} shards (at most envs per sector) cannot feed {} ranks; raise "
                      "shards/--envs or start fewer ranks",
                      shards, comm_.size()));
    }
    return shards;
  }
  // --init: the checkpoint's policy (its averaged weights) as the starting point; a fresh optimiser
  void warm_start(const std::string& ckpt) {
    Checkpoint ck = load_checkpoint(ckpt);
    if (!ck.meta.shape.same_weights(shape_) || ck.params.size() != pol_.params.size()) {
      throw CheckpointError(fmt::format("{}: --init: its network is {}; this run's (scenario {}) is {}", ckpt,
                                        ck.meta.shape.describe(), scenarios_[0].name, shape_.describe()));
    }
    pol_.params = ck.params;
  }

 private:
  std::string path(const char* name) const { return out_ + "/" + name; }
  double elapsed() const { return seconds_before_ + seconds_since(start_); }
  // the ranks agree on it: rank 0's clock decides (agree_to_stop)
  bool out_of_budget() const { return budget_spent_; }
  // after each iteration: whether the budget is spent and which stop signal any rank caught
  void agree_to_stop() {
    // both limits are honoured: whichever comes first (0 = none)
    bool spent = (cfg_.iterations > 0 && iteration_ >= cfg_.iterations) ||
                 (cfg_.max_minutes > 0 && elapsed() >= cfg_.max_minutes * 60);
    std::string flags = std::string(1, char(spent));
    comm_.broadcast(flags);
    budget_spent_ = flags[0] != 0;
    signal_ = int(comm_.max(core::StopSignals::caught()));
  }
  // the family draw the iteration about to run trains on
  int64_t draw_for(int64_t iteration) const { return cfg_.family.empty() ? 0 : iteration / cfg_.family_redraw; }
  void build_tracks(int64_t draw);
  const core::Scenario& scenario() const { return tracks_[0]->scenario; }
  bool iterate(MetricsRow& row);  // false: a non-finite value stopped the run
  void evaluate(MetricsRow& row);
  void save(const std::string& file);
  void progress(const MetricsRow& row, double secs) const;
  int fail(const std::string& what) const;
  // every rank must hold the same weights and optimiser state after an update: checked this often
  static constexpr int kCheckEvery = 10;
  bool same_on_every_rank() const {
    uint64_t w = crc32(pol_.params.data(), pol_.params.size() * sizeof(float));
    w = (w << 32) | crc32(learner_.adam.v.data(), learner_.adam.v.size() * sizeof(float));
    const int64_t h = int64_t(w >> 1);  // non-negative, so -h is too: min = -max(-h)
    return comm_.max(h) == -comm_.max(-h);
  }
  // every rank's finished episodes, in (instance, episode) order
  void gather_episodes() {
    if (comm_.size() > 1) {
      std::string mine(reinterpret_cast<const char*>(done_.data()), done_.size() * sizeof(FinishedEpisode));
      done_.clear();
      for (const std::string& b : comm_.allgather_bytes(mine)) {
        std::size_t k = done_.size();
        done_.resize(k + b.size() / sizeof(FinishedEpisode));
        std::memcpy(static_cast<void*>(done_.data() + k), b.data(), b.size());
      }
    }
    std::sort(done_.begin(), done_.end(),
              [](const auto& a, const auto& b) { return a.env != b.env ? a.env < b.env : a.episode < b.episode; });
  }

  TrainConfig cfg_;
  std::string out_;
  bool quiet_;
  const Comm& comm_ = Comm::world();
  std::vector<core::Scenario> scenarios_;  // of the current draw
  int shards_;                             // of the update's reduction (learner.hpp)
  bool budget_spent_ = false;
  int signal_ = 0;
  NetShape shape_;
  Policy pol_;  // the live weights the optimiser works on
  Policy avg_;  // their moving average: evaluated, kept, exported
  Learner learner_;
  std::vector<std::unique_ptr<Track>> tracks_;
  std::vector<core::Sector> select_;  // held-out sectors for the best checkpoint (family runs)
  int64_t draw_ = 0;
  Rollout ro_;  // every track's transitions, for the update
  std::vector<FinishedEpisode> done_;
  RunLog log_;
  int64_t iteration_ = 0;
  double agent_steps_ = 0;
  double best_score_ = -1e300, seconds_before_ = 0, seconds_to_best_ = 0;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

void Trainer::build_tracks(int64_t draw) {
  if (draw != draw_ || scenarios_.empty()) scenarios_ = training_scenarios(cfg_, draw);
  draw_ = draw;
  tracks_.clear();
  const int n = int(scenarios_.size());
  const int envs = track_envs(cfg_, scenarios_.size());
  for (int j = 0; j < n; ++j) {
    // one sector keeps the run's seed (and its single-sector results); the others get their own
    uint64_t seed = cfg_.seed + 0x9E3779B97F4A7C15ull * uint64_t(j);
    tracks_.push_back(std::make_unique<Track>(scenarios_[std::size_t(j)], envs, seed, shards_, learner_.first_shard(),
                                              learner_.local_shards()));
    if (auto shield = training_shield(cfg_)) tracks_.back()->col.set_shield(*shield, cfg_.shield_penalty);
    NetShape s = shape_for(tracks_.back()->sec, cfg_);
    if (s.own != shape_.own || s.nb != shape_.nb || s.observation != shape_.observation) {
      throw core::InputError(
          fmt::format("scenario {}: observes {} neighbours ({} observation), {} observes {} ({}); train "
                      "sectors with the same neighbours and observation together",
                      scenarios_[std::size_t(j)].name, s.nb / 8, core::observation_name(s.observation),
                      scenarios_[0].name, shape_.nb / 8, core::observation_name(shape_.observation)));
    }
  }
}

void Trainer::resume() {
  const std::string last = path("ckpt_last.bin");
  Checkpoint ck = parse_checkpoint(comm_.read_file(last), last);
  const CheckpointMeta& m = ck.meta;
  // the simulators saved belong to the draw of the last iteration run
  build_tracks(draw_for(std::max<int64_t>(0, m.iteration - 1)));
  check_resumable(ck,
                  RunIdentity{nlohmann::json::parse(core::scenario_to_json(scenario())), scenario().name, cfg_.envs,
                              cfg_.shards, cfg_.seed, shape_, pol_.params.size(), tracks_.size()},
                  last);
  pol_.params = ck.live_params;
  avg_.params = ck.params;
  learner_.adam = ck.adam;
  try {
    // every sector's whole batch; this process takes its block (any number of ranks, same shards)
    for (std::size_t j = 0; j < tracks_.size(); ++j) {
      Track& t = *tracks_[j];
      scatter_batch(ck.env_states[j], t.col.env(), t.sec, t.block, comm_.size());
    }
  } catch (const std::runtime_error& e) {
    throw CheckpointError(last + ": " + e.what());
  }
  iteration_ = m.iteration;
  best_score_ = m.best_score;
  seconds_before_ = m.elapsed_s;
  seconds_to_best_ = m.seconds_to_best;
  agent_steps_ = m.agent_steps;
  log_.load(out_, iteration_);
}

void Trainer::save(const std::string& file) {
  Checkpoint ck;
  CheckpointMeta& m = ck.meta;
  m.config = cfg_;
  m.scenario = nlohmann::json::parse(core::scenario_to_json(scenario()));
  m.shape = shape_;
  m.iteration = iteration_;
  m.best_score = best_score_;
  m.elapsed_s = elapsed();
  m.seconds_to_best = seconds_to_best_;
  m.agent_steps = agent_steps_;
  m.obs_scales = ObsScales::of(tracks_[0]->sec);
  ck.params = avg_.params;
  ck.live_params = pol_.params;
  ck.adam = learner_.adam;
  for (const auto& t : tracks_) ck.env_states.push_back(gather_batch(comm_, t->col.env(), t->sec, t->block, shards_));
  if (comm_.root()) save_checkpoint(file, ck);
}

int Trainer::fail(const std::string& what) const {
  fmt::print(stderr, "error: non-finite {} at iteration {}; stopping, {} keeps the last good state\n", what, iteration_,
             path("ckpt_last.bin"));
  return 1;
}

// one rollout and one update; the episode columns of the row
bool Trainer::iterate(MetricsRow& row) {
  if (draw_for(iteration_) != draw_) build_tracks(draw_for(iteration_));  // a new family draw
  auto t0 = std::chrono::steady_clock::now();
  double steps_before = agent_steps_;
  done_.clear();
  int64_t replaced_before = 0;
  for (auto& t : tracks_) replaced_before += t->col.shield_interventions;
  if (tracks_.size() == 1) {
    Track& t = *tracks_[0];
    double before = t.col.agent_steps;
    t.col.collect(pol_, cfg_.horizon, ro_, done_);
    agent_steps_ += t.col.agent_steps - before;
  } else {
    ro_.clear();
    for (auto& t : tracks_) {
      double before = t->col.agent_steps;
      t->col.collect(pol_, cfg_.horizon, t->ro, done_);
      agent_steps_ += t->col.agent_steps - before;
      append_rollout(ro_, t->ro);
    }
  }
  int64_t bad = 0;
  for (std::size_t q = 0; q < ro_.n * std::size_t(ro_.n_in); ++q) bad |= !std::isfinite(ro_.obs[q]);
  if (comm_.max(bad)) return fail("observation"), false;
  agent_steps_ = steps_before + double(comm_.sum(int64_t(agent_steps_ - steps_before)));
  gather_episodes();
  row.rollout_s = seconds_since(t0);
  auto t1 = std::chrono::steady_clock::now();
  row.lr = anneal(cfg_.lr, cfg_.lr_final, iteration_, cfg_.anneal_iterations);
  row.ent_coef = anneal(cfg_.ent_coef, cfg_.ent_final, iteration_, cfg_.anneal_iterations);
  std::vector<float> params_before = pol_.params;
  AdamState adam_before = learner_.adam;
  UpdateStats us = learner_.update(ro_, cfg_.update, float(row.lr), float(row.ent_coef), iteration_);
  if (!us.nonfinite.empty()) {
    pol_.params = params_before;
    learner_.adam = adam_before;
    return fail(us.nonfinite), false;
  }
  ++iteration_;
  average_params(avg_.params, pol_.params, cfg_.param_ema, iteration_);
  if (comm_.size() > 1 && iteration_ % kCheckEvery == 0 && !same_on_every_rank()) {
    fmt::print(stderr,
               "error (rank {} of {}): the ranks' parameters differ at iteration {} (a rank computed "
               "differently: mixed builds or CPUs?); stopping\n",
               comm_.rank(), comm_.size(), iteration_);
    return false;
  }
  row.update_s = seconds_since(t1);
  const PpoStats& p = us.ppo;
  double pn = std::max(1.0, p.n);
  row.iteration = double(iteration_);
  row.agent_steps = agent_steps_;
  row.agent_steps_per_s = (agent_steps_ - steps_before) / seconds_since(t0);
  int64_t replaced = -replaced_before;
  for (auto& t : tracks_) replaced += t->col.shield_interventions;
  row.shield_rate = agent_steps_ > steps_before ? double(comm_.sum(replaced)) / (agent_steps_ - steps_before) : 0.0;
  row.policy_loss = p.policy_loss / pn, row.value_loss = p.value_loss / pn, row.entropy = p.entropy / pn;
  row.approx_kl = p.approx_kl / pn, row.clip_frac = p.clip_frac / pn;
  row.explained_var = us.explained_var, row.grad_norm = us.grad_norm;
  // the episodes that finished during this rollout (nan when none)
  double g = 0, c = 0, l = 0, d = 0, spawned = 0;
  for (const auto& f : done_) {
    g += f.m.goals, c += f.m.conflicted, l += f.m.los_pairs, d += f.m.mean_delay_s(), spawned += f.m.spawned;
    log_.episodes.push_back(
        {iteration_, f.env, f.episode, f.m.goals, f.m.conflicted, f.m.los_pairs, f.m.spawned, f.m.mean_delay_s()});
  }
  double ne = done_.empty() ? NAN : double(done_.size());
  row.episodes = double(done_.size());
  row.mean_goals = g / ne, row.mean_conflicted = c / ne, row.mean_los_pairs = l / ne, row.mean_delay_s = d / ne;
  row.los_rate = spawned > 0 ? c / spawned : 0.0;
  return true;
}

// greedy evaluation of the averaged policy on held-out seeds (family runs: held-out sectors); the
// best one is kept
void Trainer::evaluate(MetricsRow& row) {
  row.eval_goals = row.eval_los_pairs = row.eval_delay_s = row.eval_fuel_kg = NAN;
  if (iteration_ % cfg_.select_every != 0 && !out_of_budget()) return;
  auto t0 = std::chrono::steady_clock::now();
  std::vector<const core::Sector*> sectors;
  if (!select_.empty()) {
    for (const auto& s : select_) sectors.push_back(&s);
  } else {
    for (const auto& t : tracks_) sectors.push_back(&t->sec);
  }
  SelectionScore s = selection_score(sectors, avg_, cfg_, best_score_);
  row.eval_goals = s.goals, row.eval_los_pairs = s.los_pairs;
  row.eval_delay_s = s.delay_s, row.eval_fuel_kg = s.fuel_kg;
  // a tie goes to the later (longer trained) policy
  if (s.score >= best_score_) {
    best_score_ = s.score;
    seconds_to_best_ = elapsed();
    save(path("ckpt_best.bin"));
  }
  row.eval_s = seconds_since(t0);
}

void Trainer::progress(const MetricsRow& r, double secs) const {
  if (quiet_) return;
  double remaining = std::numeric_limits<double>::infinity();
  if (cfg_.iterations > 0) remaining = double(cfg_.iterations - iteration_) * secs;
  if (cfg_.max_minutes > 0) remaining = std::min(remaining, cfg_.max_minutes * 60 - elapsed());
  std::string line = progress_line(r, log_.episodes.size(), remaining);
  if (::isatty(STDOUT_FILENO))
    fmt::print("\r{}", line);
  else
    fmt::print("{}\n", line);
  std::fflush(stdout);
}

TrainResult Trainer::run() {
  TrainResult result;
  if (comm_.root()) {  // every rank trains; rank 0 writes the run directory
    core::write_file_atomic(path("config.json"), config_to_json(cfg_).dump(2) + "\n");
    core::write_file_atomic(path("version.txt"), std::string(build_version()) + "\n");  // the binary that trained it
    core::write_file_atomic(path("scenario.json"), core::scenario_to_json(scenario()) + "\n");
  }
  if (!quiet_) {
    fmt::print(
        "training {} on {}: preset {}, {} instances x {} steps per rollout, {}{} threads, {} shards, {}, {} encoder, "
        "{} neighbours, {} observation, seed {}{}\n",
        out_, scenario().name + (tracks_.size() > 1 ? fmt::format(" and {} more sectors", tracks_.size() - 1) : ""),
        cfg_.preset, cfg_.envs, cfg_.horizon, comm_.size() > 1 ? fmt::format("{} ranks x ", comm_.size()) : "",
        pol_.threads(), shards_, net_impl_name(pol_.impl()), encoder_name(shape_.encoder), shape_.neighbours(),
        core::observation_name(shape_.observation), cfg_.seed,
        iteration_ > 0 ? fmt::format(", resumed at iteration {}", iteration_) : "");
  }
  core::StopSignals signals;
  start_ = std::chrono::steady_clock::now();
  agree_to_stop();
  while (!out_of_budget() && !signal_) {
    auto t0 = std::chrono::steady_clock::now();
    MetricsRow row;
    if (!iterate(row)) return result.exit_code = 1, result;
    agree_to_stop();
    evaluate(row);
    // the row goes into the log before the log and the checkpoint are written: a resume from this
    // checkpoint must find this iteration's row (its save_s is filled in after, in memory)
    row.elapsed_s = elapsed();
    log_.metrics.push_back(row);
    auto t1 = std::chrono::steady_clock::now();
    if (iteration_ % cfg_.save_every == 0 || out_of_budget()) {
      if (comm_.root()) log_.write(out_, scenario().name, scenario().aircraft_per_episode);
      save(path("ckpt_last.bin"));
    }
    if (cfg_.keep_every > 0 && iteration_ % cfg_.keep_every == 0)
      save(path(fmt::format("ckpt_{}.bin", iteration_).c_str()));
    log_.metrics.back().save_s = seconds_since(t1);
    progress(row, seconds_since(t0));
    if (cfg_.stop_goals > 0 && !std::isnan(row.eval_goals) && row.eval_goals >= cfg_.stop_goals) break;
  }
  if (comm_.root()) log_.write(out_, scenario().name, scenario().aircraft_per_episode);
  save(path("ckpt_last.bin"));
  if (!quiet_ && ::isatty(STDOUT_FILENO)) fmt::print("\n");
  result.best_checkpoint = path("ckpt_best.bin");
  result.best_score = best_score_;
  result.seconds_to_best = seconds_to_best_;
  result.agent_steps = agent_steps_;
  result.elapsed_s = elapsed();
  if (int sig = signal_) {
    if (comm_.root()) {
      fmt::print(stderr, "{}: saved {} at iteration {}; continue with --resume\n",
                 sig == SIGTERM ? "terminated" : "interrupted", path("ckpt_last.bin"), iteration_);
    }
    result.exit_code = 128 + sig;
  } else if (!quiet_) {
    fmt::print("done: {} iterations in {:.1f} s; best evaluation {:.3f} goals at {:.1f} s ({})\n", iteration_,
               elapsed(), best_score_, seconds_to_best_, result.best_checkpoint);
  }
  return result;
}

}  // namespace

TrainResult run_training(const TrainConfig& cfg, const std::string& out, bool resume, bool quiet) {
  if (cfg.iterations == 0 && cfg.max_minutes <= 0) {
    throw core::InputError("iterations, max_minutes: expected at least one limit (0 is none)");
  }
  core::spread_threads(cfg.threads);  // core/threads.hpp: a busy machine
  std::error_code ec;
  const bool fresh = !std::filesystem::exists(out, ec);
  std::filesystem::create_directories(out, ec);
  if (ec) throw core::io_error(out, "cannot create the run directory", ec.value());
  // a run killed mid-write (kill -9) left its temporary behind; the real files are whole
  core::remove_stale_temporaries(out);
  try {
    Trainer t(cfg, out, quiet);
    if (resume) t.resume();
    return t.run();
  } catch (const core::InputError&) {
    // a bad setting or scenario leaves no empty run directory behind
    if (fresh && std::filesystem::is_empty(out, ec)) std::filesystem::remove(out, ec);
    throw;
  }
}

}  // namespace airlane::train
