#include "train/trainer.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/io.hpp"
#include "core/scenario.hpp"
#include "tools/svg.hpp"
#include "train/checkpoint.hpp"
#include "train/evaluate.hpp"

namespace airlane::train {

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_sigint(int) { g_stop = true; }

using nlohmann::json;

json to_json(const TrainConfig& c) {
  const UpdateConfig& u = c.update;
  return {{"scenario", c.scenario},       {"preset", c.preset},
          {"envs", c.envs},               {"horizon", c.horizon},
          {"iterations", c.iterations},   {"max_minutes", c.max_minutes},
          {"seed", c.seed},               {"threads", c.threads},
          {"epochs", u.epochs},           {"minibatch", u.minibatch},
          {"gamma", u.gamma},             {"lambda", u.lambda},
          {"normalize_adv", u.normalize_adv}, {"max_grad_norm", u.max_grad_norm},
          {"clip", u.ppo.clip},           {"vf_coef", u.ppo.vf_coef},
          {"adam_beta1", u.adam.beta1},   {"adam_beta2", u.adam.beta2},
          {"adam_eps", u.adam.eps},       {"lr", c.lr},
          {"lr_final", c.lr_final},       {"ent_coef", c.ent_coef},
          {"ent_final", c.ent_final},     {"anneal_iterations", c.anneal_iterations},
          {"param_ema", c.param_ema},
          {"eval_every", c.eval_every},   {"eval_episodes", c.eval_episodes},
          {"confirm_episodes", c.confirm_episodes},
          {"save_every", c.save_every},   {"stop_goals", c.stop_goals}};
}

// schedules run on the iteration count, never on the clock, so a resumed run equals an uninterrupted one
float anneal(float from, float to, int64_t it, int64_t n) {
  double f = n > 0 ? std::min(1.0, double(it) / double(n)) : 1.0;
  return float(from + (to - from) * f);
}

}  // namespace

void average_params(std::vector<float>& avg, const std::vector<float>& live, float ema, int64_t it) {
  float d = std::min(ema, float(1 + it) / float(10 + it));
  for (std::size_t k = 0; k < avg.size(); ++k) avg[k] = d * avg[k] + (1.0f - d) * live[k];
}

namespace {

struct EpisodeRow {
  int64_t iteration;
  int env, episode;
  core::EpisodeMetrics m;
};

const char* kMetricsHeader =
    "iteration,elapsed_s,agent_steps,agent_steps_per_s,episodes,mean_goals,mean_conflicted,mean_los_pairs,"
    "mean_delay_s,los_rate,policy_loss,value_loss,entropy,approx_kl,clip_frac,explained_var,grad_norm,lr,ent_coef,"
    "eval_goals,eval_los_pairs,eval_delay_s";
const char* kEpisodesHeader = "iteration,env,episode,goals,conflicted,los_pairs,spawned,delay_s";

// lines of a CSV whose first column (iteration) is <= upto; the header is dropped
std::vector<std::string> csv_rows_upto(const std::string& path, int64_t upto) {
  std::vector<std::string> rows;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (std::stoll(line.substr(0, line.find(','))) <= upto) rows.push_back(line);
  }
  return rows;
}

std::string learning_curve(const std::string& scenario, const std::vector<double>& goals, int total) {
  std::vector<double> x(goals.size());
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = double(i + 1);
  tools::Series raw{"goals per episode", x, goals, "#9ecae1", 1.0, 0.6};
  tools::Series mean{"30-episode rolling mean", x, tools::rolling_mean(goals, 30), "#08519c", 2.0, 1.0};
  return tools::line_chart_svg(fmt::format("{}: goals per training episode (of {})", scenario, total), "training episode",
                              "goals (aircraft exited without LOS)", {raw, mean});
}

}  // namespace

TrainConfig preset_config(const std::string& name) {
  TrainConfig c;
  c.preset = name;
  if (name == "default") return c;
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
  throw std::invalid_argument("unknown preset \"" + name + "\" (expected default or paper)");
}

void apply_config_json(TrainConfig& c, const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text, nullptr, true, true);
  } catch (const json::parse_error& e) {
    std::string w = e.what();
    throw core::ScenarioError(fmt::format("{}: {}", source, w.substr(w.find("parse error"))));
  }
  if (!j.is_object()) throw core::ScenarioError(source + ": (top level): expected a JSON object");
  json known = to_json(c);
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    if (!known.contains(k)) throw core::ScenarioError(fmt::format("{}: {}: unknown field", source, k));
    const json& v = *it;
    bool want_string = known[k].is_string(), want_bool = known[k].is_boolean();
    if ((want_string && !v.is_string()) || (want_bool && !v.is_boolean()) || (!want_string && !want_bool && !v.is_number())) {
      throw core::ScenarioError(fmt::format("{}: {}: expected a {}, got {}", source, k,
                                            want_string ? "string" : want_bool ? "boolean" : "number", v.dump()));
    }
    if (v.is_number() && (!std::isfinite(v.get<double>()) || v.get<double>() < 0)) {
      throw core::ScenarioError(fmt::format("{}: {}: expected a non-negative number, got {}", source, k, v.dump()));
    }
    known[k] = v;
  }
  auto& u = c.update;
  c.scenario = known["scenario"];
  c.preset = known["preset"];
  c.envs = known["envs"];
  c.horizon = known["horizon"];
  c.iterations = known["iterations"];
  c.max_minutes = known["max_minutes"];
  c.seed = known["seed"];
  c.threads = known["threads"];
  u.epochs = known["epochs"];
  u.minibatch = known["minibatch"];
  u.gamma = known["gamma"];
  u.lambda = known["lambda"];
  u.normalize_adv = known["normalize_adv"];
  u.max_grad_norm = known["max_grad_norm"];
  u.ppo.clip = known["clip"];
  u.ppo.vf_coef = known["vf_coef"];
  u.adam.beta1 = known["adam_beta1"];
  u.adam.beta2 = known["adam_beta2"];
  u.adam.eps = known["adam_eps"];
  c.lr = known["lr"];
  c.lr_final = known["lr_final"];
  c.ent_coef = known["ent_coef"];
  c.ent_final = known["ent_final"];
  c.anneal_iterations = known["anneal_iterations"];
  c.param_ema = known["param_ema"];
  c.eval_every = known["eval_every"];
  c.eval_episodes = known["eval_episodes"];
  c.confirm_episodes = known["confirm_episodes"];
  c.save_every = known["save_every"];
  c.stop_goals = known["stop_goals"];
  if (c.envs < 1 || c.horizon < 1 || u.epochs < 1 || u.minibatch < 1 || c.eval_episodes < 1) {
    throw core::ScenarioError(source + ": envs, horizon, epochs, minibatch, eval_episodes: expected at least 1");
  }
  if (c.param_ema >= 1) {
    throw core::ScenarioError(fmt::format("{}: param_ema: expected a decay below 1, got {}", source, c.param_ema));
  }
}

std::string config_to_json(const TrainConfig& cfg) { return to_json(cfg).dump(2); }

TrainResult run_training(const TrainConfig& cfg_in, const std::string& out, bool resume, bool quiet) {
  namespace fs = std::filesystem;
  TrainConfig cfg = cfg_in;
  fs::create_directories(out);
  const std::string last_path = out + "/ckpt_last.bin", best_path = out + "/ckpt_best.bin";
  core::Scenario scenario = core::load_scenario(cfg.scenario);
  core::Sector sec = core::build_sector(scenario);
  NetShape shape = shape_for(sec);
  Policy pol(shape, cfg.threads);
  Learner learner(pol, cfg.seed);
  init_params(shape, pol.params.data(), cfg.seed);
  Policy eval_pol(shape, cfg.threads);  // holds the averaged weights
  eval_pol.params = pol.params;
  Collector col(sec, cfg.envs, cfg.seed);
  int64_t iteration = 0;
  double best_score = -1e300, seconds_before = 0, seconds_to_best = 0, agent_steps = 0;
  std::vector<std::string> metric_rows, episode_rows;
  std::vector<double> episode_goals;

  if (resume) {
    Checkpoint ck = load_checkpoint(last_path);
    json conf = json::parse(ck.conf_json);
    TrainConfig saved = preset_config("default");
    apply_config_json(saved, conf["config"].dump(), last_path);
    std::string saved_scenario = conf["scenario"].dump();
    if (saved_scenario != json::parse(core::scenario_to_json(scenario)).dump()) {
      throw CheckpointError(fmt::format("{}: trained on scenario \"{}\", but this run asks for \"{}\"", last_path,
                                        conf["scenario"]["name"].get<std::string>(), scenario.name));
    }
    if (saved.envs != cfg.envs || saved.seed != cfg.seed) {
      throw CheckpointError(fmt::format("{}: saved with --envs {} --seed {}; resume with the same", last_path, saved.envs,
                                        saved.seed));
    }
    if (ck.params.size() != pol.params.size()) throw CheckpointError(last_path + ": network shape mismatch");
    pol.params = ck.live_params;
    eval_pol.params = ck.params;
    learner.adam = ck.adam;
    try {
      core::deserialize_batch(col.env(), ck.env_state);
    } catch (const std::runtime_error& e) {
      throw CheckpointError(last_path + ": " + e.what());
    }
    iteration = conf["iteration"];
    best_score = conf["best_score"];
    seconds_before = conf["elapsed_s"];
    seconds_to_best = conf["seconds_to_best"];
    agent_steps = conf["agent_steps"];
    col.agent_steps = agent_steps;
    metric_rows = csv_rows_upto(out + "/metrics.csv", iteration);
    episode_rows = csv_rows_upto(out + "/episodes.csv", iteration);
    for (const auto& r : episode_rows) {
      std::stringstream ss(r);
      std::string f;
      for (int k = 0; k < 4; ++k) std::getline(ss, f, ',');
      episode_goals.push_back(std::stod(f));
    }
  }
  core::write_file_atomic(out + "/config.json", config_to_json(cfg) + "\n");
  core::write_file_atomic(out + "/scenario.json", core::scenario_to_json(scenario) + "\n");

  auto save = [&](const std::string& path, double elapsed) {
    Checkpoint ck;
    json conf = {{"config", to_json(cfg)},
                 {"scenario", json::parse(core::scenario_to_json(scenario))},
                 {"shape", {{"own", shape.own}, {"nb", shape.nb}, {"enc", shape.enc}, {"hidden", shape.hidden},
                            {"actions", shape.actions}}},
                 {"iteration", iteration},
                 {"best_score", best_score},
                 {"elapsed_s", elapsed},
                 {"seconds_to_best", seconds_to_best},
                 {"agent_steps", col.agent_steps},
                 {"obs_scales", {{"distance_nm", core::Sector::kDistScaleNm}, {"separation_nm", core::Sector::kSepScaleNm},
                                 {"route_nm", sec.max_route_nm}, {"tas_min_kt", sec.tas_min_kt},
                                 {"tas_max_kt", sec.tas_max_kt}, {"accel_kt_s", scenario.accel_kt_s}}}};
    ck.conf_json = conf.dump();
    ck.params = eval_pol.params;
    ck.live_params = pol.params;
    ck.adam = learner.adam;
    ck.env_state = core::serialize_batch(col.env());
    save_checkpoint(path, ck);
  };
  auto write_logs = [&]() {
    std::string m = std::string(kMetricsHeader) + "\n", e = std::string(kEpisodesHeader) + "\n";
    for (const auto& r : metric_rows) m += r + "\n";
    for (const auto& r : episode_rows) e += r + "\n";
    core::write_file_atomic(out + "/metrics.csv", m);
    core::write_file_atomic(out + "/episodes.csv", e);
    core::write_file_atomic(out + "/curve.svg", learning_curve(scenario.name, episode_goals, scenario.aircraft_per_episode));
  };

  g_stop = false;
  auto old_handler = std::signal(SIGINT, on_sigint);
  const bool tty = ::isatty(STDOUT_FILENO) && !quiet;
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return seconds_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  Rollout ro;
  std::vector<FinishedEpisode> done;
  TrainResult result;
  if (!quiet) {
    fmt::print("training {} on {}: preset {}, {} instances x {} steps per rollout, {} threads, seed {}{}\n", out,
               scenario.name, cfg.preset, cfg.envs, cfg.horizon, pol.threads(), cfg.seed,
               resume ? fmt::format(", resumed at iteration {}", iteration) : "");
  }
  while (true) {
    if (cfg.iterations > 0 && iteration >= cfg.iterations) break;
    if (cfg.iterations == 0 && elapsed() >= cfg.max_minutes * 60) break;
    if (g_stop) break;
    auto t0 = std::chrono::steady_clock::now();
    double steps_before = col.agent_steps;
    done.clear();
    col.collect(pol, cfg.horizon, ro, done);
    for (std::size_t q = 0; q < ro.n * std::size_t(ro.n_in); ++q) {
      if (!std::isfinite(ro.obs[q])) {
        fmt::print(stderr, "error: non-finite observation at iteration {}; stopping, {} keeps the last good state\n",
                   iteration, last_path);
        result.exit_code = 1;
        std::signal(SIGINT, old_handler);
        return result;
      }
    }
    float lr = anneal(cfg.lr, cfg.lr_final, iteration, cfg.anneal_iterations);
    float ent = anneal(cfg.ent_coef, cfg.ent_final, iteration, cfg.anneal_iterations);
    std::vector<float> params_before = pol.params;
    AdamState adam_before = learner.adam;
    UpdateStats us = learner.update(ro, cfg.update, lr, ent, iteration);
    if (!us.nonfinite.empty()) {
      pol.params = params_before;
      learner.adam = adam_before;
      fmt::print(stderr, "error: non-finite {} at iteration {}; stopping, {} keeps the last good state\n", us.nonfinite,
                 iteration, last_path);
      result.exit_code = 1;
      std::signal(SIGINT, old_handler);
      return result;
    }
    ++iteration;
    average_params(eval_pol.params, pol.params, cfg.param_ema, iteration);
    double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    double sps = (col.agent_steps - steps_before) / secs;
    // episode metrics of the episodes that finished during this rollout
    double g = 0, c = 0, l = 0, d = 0, spawned = 0;
    for (const auto& f : done) {
      g += f.m.goals;
      c += f.m.conflicted;
      l += f.m.los_pairs;
      d += f.m.mean_delay_s();
      spawned += f.m.spawned;
      episode_goals.push_back(f.m.goals);
      episode_rows.push_back(fmt::format("{},{},{},{},{},{},{},{:.3f}", iteration, f.env, f.episode, f.m.goals,
                                         f.m.conflicted, f.m.los_pairs, f.m.spawned, f.m.mean_delay_s()));
    }
    // NaN when no episode finished in this rollout (written as nan, shown as -)
    double ne = done.empty() ? NAN : double(done.size());
    // greedy evaluation on held-out seeds; the best one is kept
    double eval_goals = NAN, eval_los = NAN, eval_delay = NAN;
    bool last_iteration = (cfg.iterations > 0 && iteration >= cfg.iterations) ||
                          (cfg.iterations == 0 && elapsed() >= cfg.max_minutes * 60);
    if (iteration % cfg.eval_every == 0 || last_iteration) {
      auto mean_of = [](const std::vector<kernels::EpisodeRecord>& eps, double& goals, double& los, double& delay) {
        goals = los = delay = 0;
        for (const auto& r : eps) {
          goals += r.m.goals;
          los += r.m.los_pairs;
          delay += r.m.mean_delay_s();
        }
        goals /= double(eps.size());
        los /= double(eps.size());
        delay /= double(eps.size());
      };
      auto eps = evaluate_policy(sec, eval_pol, cfg.eval_episodes, cfg.seed + 1000003, true, cfg.threads);
      mean_of(eps, eval_goals, eval_los, eval_delay);
      // goals first; among equals, less delay; a tie goes to the later (longer trained) policy
      auto score_of = [](double goals, double delay) { return goals - 1e-4 * std::max(0.0, delay); };
      double score = score_of(eval_goals, eval_delay);
      if (score >= best_score && cfg.confirm_episodes > 0) {
        // a candidate: scored again over more held-out episodes, so that one lucky screening does
        // not win (the last LOS events are rarer than one per hundred episodes)
        auto more = evaluate_policy(sec, eval_pol, cfg.confirm_episodes, cfg.seed + 2000003, true, cfg.threads);
        eps.insert(eps.end(), more.begin(), more.end());
        double goals, los, delay;
        mean_of(eps, goals, los, delay);
        score = score_of(goals, delay);
      }
      if (score >= best_score) {
        best_score = score;
        seconds_to_best = elapsed();
        save(best_path, elapsed());
      }
    }
    const PpoStats& p = us.ppo;
    double pn = std::max(1.0, p.n);
    metric_rows.push_back(fmt::format(
        "{},{:.2f},{:.0f},{:.0f},{},{:.4f},{:.4f},{:.4f},{:.2f},{:.5f},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.4f},{:.4f},"
        "{:.3g},{:.3g},{:.4f},{:.4f},{:.2f}",
        iteration, elapsed(), col.agent_steps, sps, done.size(), g / ne, c / ne, l / ne, d / ne,
        spawned > 0 ? c / spawned : 0.0, p.policy_loss / pn, p.value_loss / pn, p.entropy / pn, p.approx_kl / pn,
        p.clip_frac / pn, us.explained_var, us.grad_norm, lr, ent, eval_goals, eval_los, eval_delay));
    if (iteration % cfg.save_every == 0 || last_iteration) {
      write_logs();
      save(last_path, elapsed());
    }
    if (!quiet) {
      double remaining = cfg.iterations > 0 ? (cfg.iterations - iteration) * secs : cfg.max_minutes * 60 - elapsed();
      std::string line = fmt::format(
          "iter {:>5} | episodes {:>6} | {:>6.2f} M agent-steps/s | goals {:>6} | LOS rate {:>6} | eval {:>6} | "
          "ETA {:>4.0f}:{:02.0f}",
          iteration, episode_goals.size(), sps / 1e6, done.empty() ? std::string("-") : fmt::format("{:.2f}", g / ne),
          spawned > 0 ? fmt::format("{:.2f}%", 100 * c / spawned) : std::string("-"),
          std::isnan(eval_goals) ? std::string("-") : fmt::format("{:.2f}", eval_goals), std::floor(std::max(0.0, remaining) / 60),
          std::fmod(std::max(0.0, remaining), 60.0));
      if (tty) fmt::print("\r{}", line);
      else fmt::print("{}\n", line);
      std::fflush(stdout);
    }
    if (cfg.stop_goals > 0 && !std::isnan(eval_goals) && eval_goals >= cfg.stop_goals) break;
  }
  write_logs();
  save(last_path, elapsed());
  std::signal(SIGINT, old_handler);
  if (tty) fmt::print("\n");
  result.best_checkpoint = best_path;
  result.best_score = best_score;
  result.seconds_to_best = seconds_to_best;
  if (g_stop) {
    fmt::print(stderr, "interrupted: saved {} at iteration {}; continue with --resume\n", last_path, iteration);
    result.exit_code = 130;
  } else if (!quiet) {
    fmt::print("done: {} iterations in {:.1f} s; best evaluation {:.3f} goals at {:.1f} s ({})\n", iteration, elapsed(),
               best_score, seconds_to_best, best_path);
  }
  return result;
}

}  // namespace airlane::train
