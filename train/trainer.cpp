#include "train/trainer.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>

#include "core/io.hpp"
#include "core/scenario.hpp"
#include "train/checkpoint.hpp"
#include "train/evaluate.hpp"
#include "train/learner.hpp"
#include "train/rollout.hpp"
#include "train/runlog.hpp"

namespace airlane::train {

void average_params(std::vector<float>& avg, const std::vector<float>& live, float ema, int64_t it) {
  float d = std::min(ema, float(1 + it) / float(10 + it));
  for (std::size_t k = 0; k < avg.size(); ++k) avg[k] = d * avg[k] + (1.0f - d) * live[k];
}

SelectionScore selection_score(const core::Sector& sec, Policy& pol, const TrainConfig& cfg, double best_so_far) {
  auto score_of = [](std::vector<kernels::EpisodeRecord>& eps, bool confirmed) {
    SelectionScore s;
    for (const auto& r : eps) {
      s.goals += r.m.goals;
      s.los_pairs += r.m.los_pairs;
      s.delay_s += r.m.mean_delay_s();
    }
    s.episodes = int(eps.size());
    s.goals /= s.episodes;
    s.los_pairs /= s.episodes;
    s.delay_s /= s.episodes;
    s.score = s.goals - 1e-4 * std::max(0.0, s.delay_s);
    s.confirmed = confirmed;
    return s;
  };
  auto eps = evaluate_policy(sec, pol, cfg.eval_episodes, cfg.seed + kScreenSeed, true, cfg.threads);
  SelectionScore s = score_of(eps, false);
  if (s.score < best_so_far || cfg.confirm_episodes <= 0) return s;
  auto more = evaluate_policy(sec, pol, cfg.confirm_episodes, cfg.seed + kConfirmSeed, true, cfg.threads);
  eps.insert(eps.end(), more.begin(), more.end());
  SelectionScore c = score_of(eps, true);
  // the logged evaluation stays the screening's, comparable across iterations
  c.goals = s.goals, c.los_pairs = s.los_pairs, c.delay_s = s.delay_s;
  return c;
}

namespace {

std::atomic<int> g_signal{0};
extern "C" void on_stop_signal(int sig) { g_signal = sig; }

// SIGINT and SIGTERM (what batch schedulers send) ask the run to save and stop; the previous
// handlers come back when the guard goes, also when an exception leaves the run
class StopSignals {
 public:
  StopSignals() {
    g_signal = 0;
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~StopSignals() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;
  static int caught() { return g_signal.load(); }

 private:
  struct sigaction old_int_ {}, old_term_ {};
};

// schedules run on the iteration count, never on the clock, so a resumed run equals an uninterrupted one
float anneal(float from, float to, int64_t it, int64_t n) {
  double f = n > 0 ? std::min(1.0, double(it) / double(n)) : 1.0;
  return float(from + (to - from) * f);
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// the scenario trained on: the named one, with the config's reward.delay_per_s when it sets one
core::Scenario scenario_for(const TrainConfig& cfg) {
  core::Scenario s = core::load_scenario(cfg.scenario);
  if (cfg.reward_delay_per_s > 0) s.reward_delay_per_s = cfg.reward_delay_per_s;
  return s;
}

class Trainer {
 public:
  Trainer(const TrainConfig& cfg, const std::string& out, bool quiet)
      : cfg_(cfg),
        out_(out),
        quiet_(quiet),
        scenario_(scenario_for(cfg)),
        sec_(core::build_sector(scenario_)),
        shape_(shape_for(sec_)),
        pol_(shape_, cfg.threads, parse_net_impl(cfg.precision)),
        avg_(shape_, cfg.threads, pol_.impl()),
        learner_(pol_, cfg.seed),
        col_(sec_, cfg.envs, cfg.seed) {
    init_params(shape_, pol_.params.data(), cfg.seed);
    avg_.params = pol_.params;
  }

  void resume();
  TrainResult run();

 private:
  std::string path(const char* name) const { return out_ + "/" + name; }
  double elapsed() const { return seconds_before_ + seconds_since(start_); }
  bool out_of_budget() const {
    return cfg_.iterations > 0 ? iteration_ >= cfg_.iterations : elapsed() >= cfg_.max_minutes * 60;
  }
  bool iterate(MetricsRow& row);  // false: a non-finite value stopped the run
  void evaluate(MetricsRow& row);
  void save(const std::string& file);
  void progress(const MetricsRow& row, double secs) const;
  int fail(const std::string& what) const;

  TrainConfig cfg_;
  std::string out_;
  bool quiet_;
  core::Scenario scenario_;
  core::Sector sec_;
  NetShape shape_;
  Policy pol_;  // the live weights the optimiser works on
  Policy avg_;  // their moving average: evaluated, kept, exported
  Learner learner_;
  Collector col_;
  Rollout ro_;
  std::vector<FinishedEpisode> done_;
  RunLog log_;
  int64_t iteration_ = 0;
  double best_score_ = -1e300, seconds_before_ = 0, seconds_to_best_ = 0;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

void Trainer::resume() {
  const std::string last = path("ckpt_last.bin");
  Checkpoint ck = load_checkpoint(last);
  const CheckpointMeta& m = ck.meta;
  if (m.scenario != nlohmann::json::parse(core::scenario_to_json(scenario_))) {
    throw CheckpointError(fmt::format("{}: trained on scenario \"{}\", but this run asks for \"{}\"", last,
                                      m.scenario_name(), scenario_.name));
  }
  if (m.config.envs != cfg_.envs || m.config.seed != cfg_.seed) {
    throw CheckpointError(fmt::format("{}: saved with --envs {} --seed {}; resume with the same", last, m.config.envs,
                                      m.config.seed));
  }
  if (ck.params.size() != pol_.params.size()) throw CheckpointError(last + ": network shape mismatch");
  pol_.params = ck.live_params;
  avg_.params = ck.params;
  learner_.adam = ck.adam;
  try {
    core::deserialize_batch(col_.env(), ck.env_state);
  } catch (const std::runtime_error& e) {
    throw CheckpointError(last + ": " + e.what());
  }
  iteration_ = m.iteration;
  best_score_ = m.best_score;
  seconds_before_ = m.elapsed_s;
  seconds_to_best_ = m.seconds_to_best;
  col_.agent_steps = m.agent_steps;
  log_.load(out_, iteration_);
}

void Trainer::save(const std::string& file) {
  Checkpoint ck;
  CheckpointMeta& m = ck.meta;
  m.config = cfg_;
  m.scenario = nlohmann::json::parse(core::scenario_to_json(scenario_));
  m.shape = shape_;
  m.iteration = iteration_;
  m.best_score = best_score_;
  m.elapsed_s = elapsed();
  m.seconds_to_best = seconds_to_best_;
  m.agent_steps = col_.agent_steps;
  m.obs_scales = ObsScales::of(sec_);
  ck.params = avg_.params;
  ck.live_params = pol_.params;
  ck.adam = learner_.adam;
  ck.env_state = core::serialize_batch(col_.env());
  save_checkpoint(file, ck);
}

int Trainer::fail(const std::string& what) const {
  fmt::print(stderr, "error: non-finite {} at iteration {}; stopping, {} keeps the last good state\n", what, iteration_,
             path("ckpt_last.bin"));
  return 1;
}

// one rollout and one update; the episode columns of the row
bool Trainer::iterate(MetricsRow& row) {
  auto t0 = std::chrono::steady_clock::now();
  double steps_before = col_.agent_steps;
  done_.clear();
  col_.collect(pol_, cfg_.horizon, ro_, done_);
  for (std::size_t q = 0; q < ro_.n * std::size_t(ro_.n_in); ++q) {
    if (!std::isfinite(ro_.obs[q])) return fail("observation"), false;
  }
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
  row.update_s = seconds_since(t1);
  const PpoStats& p = us.ppo;
  double pn = std::max(1.0, p.n);
  row.iteration = double(iteration_);
  row.agent_steps = col_.agent_steps;
  row.agent_steps_per_s = (col_.agent_steps - steps_before) / seconds_since(t0);
  row.policy_loss = p.policy_loss / pn, row.value_loss = p.value_loss / pn, row.entropy = p.entropy / pn;
  row.approx_kl = p.approx_kl / pn, row.clip_frac = p.clip_frac / pn;
  row.explained_var = us.explained_var, row.grad_norm = us.grad_norm;
  // the episodes that finished during this rollout (nan when none)
  double g = 0, c = 0, l = 0, d = 0, spawned = 0;
  for (const auto& f : done_) {
    g += f.m.goals, c += f.m.conflicted, l += f.m.los_pairs, d += f.m.mean_delay_s(), spawned += f.m.spawned;
    log_.episodes.push_back({iteration_, f.env, f.episode, f.m.goals, f.m.conflicted, f.m.los_pairs, f.m.spawned,
                             f.m.mean_delay_s()});
  }
  double ne = done_.empty() ? NAN : double(done_.size());
  row.episodes = double(done_.size());
  row.mean_goals = g / ne, row.mean_conflicted = c / ne, row.mean_los_pairs = l / ne, row.mean_delay_s = d / ne;
  row.los_rate = spawned > 0 ? c / spawned : 0.0;
  return true;
}

// greedy evaluation of the averaged policy on held-out seeds; the best one is kept
void Trainer::evaluate(MetricsRow& row) {
  row.eval_goals = row.eval_los_pairs = row.eval_delay_s = NAN;
  if (iteration_ % cfg_.eval_every != 0 && !out_of_budget()) return;
  auto t0 = std::chrono::steady_clock::now();
  SelectionScore s = selection_score(sec_, avg_, cfg_, best_score_);
  row.eval_goals = s.goals, row.eval_los_pairs = s.los_pairs, row.eval_delay_s = s.delay_s;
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
  double remaining = cfg_.iterations > 0 ? double(cfg_.iterations - iteration_) * secs : cfg_.max_minutes * 60 - elapsed();
  remaining = std::max(0.0, remaining);
  std::string line = fmt::format(
      "iter {:>5} | episodes {:>6} | {:>6.2f} M agent-steps/s | goals {:>6} | LOS rate {:>6} | eval {:>6} | ETA {:>4.0f}:{:02.0f}",
      iteration_, log_.episodes.size(), r.agent_steps_per_s / 1e6,
      std::isnan(r.mean_goals) ? std::string("-") : fmt::format("{:.2f}", r.mean_goals),
      r.episodes > 0 ? fmt::format("{:.2f}%", 100 * r.los_rate) : std::string("-"),
      std::isnan(r.eval_goals) ? std::string("-") : fmt::format("{:.2f}", r.eval_goals), std::floor(remaining / 60),
      std::fmod(remaining, 60.0));
  if (::isatty(STDOUT_FILENO)) fmt::print("\r{}", line);
  else fmt::print("{}\n", line);
  std::fflush(stdout);
}

TrainResult Trainer::run() {
  TrainResult result;
  core::write_file_atomic(path("config.json"), config_to_json(cfg_).dump(2) + "\n");
  core::write_file_atomic(path("scenario.json"), core::scenario_to_json(scenario_) + "\n");
  if (!quiet_) {
    fmt::print("training {} on {}: preset {}, {} instances x {} steps per rollout, {} threads, {}, seed {}{}\n", out_,
               scenario_.name, cfg_.preset, cfg_.envs, cfg_.horizon, pol_.threads(), net_impl_name(pol_.impl()), cfg_.seed,
               iteration_ > 0 ? fmt::format(", resumed at iteration {}", iteration_) : "");
  }
  StopSignals signals;
  start_ = std::chrono::steady_clock::now();
  while (!out_of_budget() && !StopSignals::caught()) {
    auto t0 = std::chrono::steady_clock::now();
    MetricsRow row;
    if (!iterate(row)) return result.exit_code = 1, result;
    evaluate(row);
    // the row goes into the log before the log and the checkpoint are written: a resume from this
    // checkpoint must find this iteration's row (its save_s is filled in after, in memory)
    row.elapsed_s = elapsed();
    log_.metrics.push_back(row);
    auto t1 = std::chrono::steady_clock::now();
    if (iteration_ % cfg_.save_every == 0 || out_of_budget()) {
      log_.write(out_, scenario_.name, scenario_.aircraft_per_episode);
      save(path("ckpt_last.bin"));
    }
    log_.metrics.back().save_s = seconds_since(t1);
    progress(row, seconds_since(t0));
    if (cfg_.stop_goals > 0 && !std::isnan(row.eval_goals) && row.eval_goals >= cfg_.stop_goals) break;
  }
  log_.write(out_, scenario_.name, scenario_.aircraft_per_episode);
  save(path("ckpt_last.bin"));
  if (!quiet_ && ::isatty(STDOUT_FILENO)) fmt::print("\n");
  result.best_checkpoint = path("ckpt_best.bin");
  result.best_score = best_score_;
  result.seconds_to_best = seconds_to_best_;
  result.agent_steps = col_.agent_steps;
  result.elapsed_s = elapsed();
  if (int sig = StopSignals::caught()) {
    fmt::print(stderr, "{}: saved {} at iteration {}; continue with --resume\n",
               sig == SIGTERM ? "terminated" : "interrupted", path("ckpt_last.bin"), iteration_);
    result.exit_code = 128 + sig;
  } else if (!quiet_) {
    fmt::print("done: {} iterations in {:.1f} s; best evaluation {:.3f} goals at {:.1f} s ({})\n", iteration_, elapsed(),
               best_score_, seconds_to_best_, result.best_checkpoint);
  }
  return result;
}

}  // namespace

TrainResult run_training(const TrainConfig& cfg, const std::string& out, bool resume, bool quiet) {
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) throw core::io_error(out, "cannot create the run directory", ec.value());
  // a run killed mid-write (kill -9) left its temporary behind; the real files are whole
  core::remove_stale_temporaries(out);
  Trainer t(cfg, out, quiet);
  if (resume) t.resume();
  return t.run();
}

}  // namespace airlane::train
