// `airlane bench`: agent-steps per second of the scalar and the vectorized step on the same work
#include <fmt/format.h>

#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "bench/rates.hpp"
#include "core/io.hpp"
#include "core/scenario.hpp"
#include "core/threads.hpp"
#include "tools/commands.hpp"
#include "train/config.hpp"
#include "train/dnnl_net.hpp"
#include "train/evaluate.hpp"
#include "train/policy.hpp"
#include "train/trainer.hpp"

namespace airlane::tools {

namespace {

// a process that keeps one core busy (pinned to the last core) until the object goes: what a
// browser or a second job does to a shared machine
class BusyCore {
 public:
  BusyCore() {
    const pid_t parent = getpid();
    pid_ = fork();
    if (pid_ < 0) throw core::IoError("--contend: fork failed");
    if (pid_ == 0) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);   // a bench killed outright leaves no spinning child
      if (getppid() != parent) _exit(0);  // (it died before that line)
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(sysconf(_SC_NPROCESSORS_ONLN) - 1, &set);
      sched_setaffinity(0, sizeof set, &set);
      std::atomic<unsigned long> spin{0};
      for (;;) spin.fetch_add(1, std::memory_order_relaxed);
    }
  }
  ~BusyCore() {
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
  }
  BusyCore(const BusyCore&) = delete;
  BusyCore& operator=(const BusyCore&) = delete;

 private:
  pid_t pid_ = -1;
};

}  // namespace

using bench::kForwardFlop;
using bench::kUpdateFlop;

void add_bench(CLI::App& app) {
  struct Opts {
    std::string scenario = "case1", preset, experiment;
    int envs = 4096, threads = 2, steps = 400, reps = 3, batch = 4096;
    uint64_t seed = 1;
    bool json = false, no_learner = false, contend = false;
    int train_iterations = 40;
    // issue 31: sectors with ~300 and ~1,200 aircraft in the air at once
    std::vector<std::string> dense = {"uam-dense", "uam-dense-xl"};
    int dense_envs = 128, dense_warmup = -1, dense_steps = 200;
    int safety_envs = 2048;
  };
  auto o = std::make_shared<Opts>();
  auto* c = app.add_subcommand("bench", "agent-steps/s of the scalar and vectorized step (and the learner)");
  c->add_option("--scenario", o->scenario)->capture_default_str();
  c->add_option("--envs", o->envs, "sector instances")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  c->add_option("--threads", o->threads)->capture_default_str();
  c->add_option("--steps", o->steps, "decision steps per timed run, from reset")->capture_default_str();
  c->add_option("--reps", o->reps, "timed runs (the median is reported)")->capture_default_str();
  c->add_option("--batch", o->batch, "learner batch size")->capture_default_str();
  c->add_option("--seed", o->seed)->capture_default_str();
  c->add_flag("--no-learner", o->no_learner, "skip the network and training benchmarks");
  c->add_option("--preset", o->preset,
                "the training configuration whose network and training are measured (default: "
                "default, or the experiment file's)");
  c->add_option("--experiment", o->experiment, "... or an experiment file's (its preset key, then its keys)");
  c->add_option("--train-iterations", o->train_iterations,
                "iterations of the short default-preset training timed end to end (0: skip)")
      ->capture_default_str();
  c->add_flag("--contend", o->contend,
              "measure again with another process busy on one core: the step and the training on --threads "
              "and on 1 thread (needs at least 2 cores)");
  c->add_option("--dense", o->dense,
                "dense sectors measured beside --scenario, full (after --dense-warmup steps), with the "
                "neighbour grid and with all pairs")
      ->capture_default_str();
  c->add_option("--dense-envs", o->dense_envs,
                "instances of the first dense sector; the others get about as many slots in all, in "
                "multiples of 16 (0: skip them)")
      ->check(CLI::Range(0, 1 << 16))
      ->capture_default_str();
  c->add_option("--dense-warmup", o->dense_warmup,
                "decision steps flown untimed before the timed runs (-1: 1.2 x the longest route's transit "
                "at the nominal speed, so that the sector is full)")
      ->check(CLI::Range(-1, 1 << 20))
      ->capture_default_str();
  c->add_option("--dense-steps", o->dense_steps, "decision steps per timed run of it")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  c->add_option("--safety-envs", o->safety_envs,
                "episodes of --scenario flown as `airlane safety` flies them, with the rule and with the "
                "configuration's network (initial weights), one per instance (0: skip)")
      ->check(CLI::Range(0, 1 << 20))
      ->capture_default_str();
  c->add_flag("--json", o->json, "print JSON");
  c->callback([o] {
    core::spread_threads(o->threads);  // core/threads.hpp: a busy machine
    if (o->contend && sysconf(_SC_NPROCESSORS_ONLN) < 2) {
      throw core::InputError("--contend: needs at least 2 cores (this machine has 1): one is kept busy");
    }
    core::Sector sec = core::build_sector(core::load_scenario(o->scenario));
    // a short default-preset training, evaluations (every 20 iterations) included, whole wall time
    // the configuration measured end to end and whose network is benchmarked beside the paper MLP
    nlohmann::json file = nlohmann::json::object();
    if (!o->experiment.empty()) file = core::parse_json(core::read_file(o->experiment), o->experiment);
    if (o->experiment.empty() || !o->preset.empty()) file["preset"] = o->preset.empty() ? "default" : o->preset;
    train::TrainConfig run_cfg = train::experiment_config(file, o->experiment.empty() ? "--preset" : o->experiment);
    run_cfg.scenario = o->scenario;
    // that configuration's network: its shape, on the sector it trains on, and its implementation
    const core::Sector csec = core::build_sector(train::training_scenarios(run_cfg, 0)[0]);
    const train::NetShape cfg_shape = train::shape_for(csec, run_cfg);
    const train::NetImpl cfg_impl = train::runnable(train::parse_net_impl(run_cfg.precision));
    auto train_rate = [&](int threads) {
      train::TrainConfig cfg = run_cfg;
      cfg.scenario = o->scenario;
      cfg.threads = threads;
      cfg.seed = o->seed;
      cfg.iterations = o->train_iterations;
      std::string dir = (std::filesystem::temp_directory_path() / fmt::format("airlane_bench_{}", ::getpid())).string();
      train::TrainResult tr = train::run_training(cfg, dir, false, true);
      std::filesystem::remove_all(dir);
      return tr.agent_steps / tr.elapsed_s;
    };
    auto simd = bench::measure_step(sec, o->envs, o->threads, kernels::Impl::kSimd, o->steps, o->reps, o->seed);
    auto scalar = bench::measure_step(sec, o->envs, o->threads, kernels::Impl::kScalar, o->steps, o->reps, o->seed);
    nlohmann::json j;
    j["scenario"] = sec.scenario.name;
    j["envs"] = o->envs;
    j["threads"] = o->threads;
    j["substep_s"] = sec.scenario.substep_s;
    j["decision_interval_s"] = sec.scenario.decision_interval_s;
    j["actions"] = "random";
    j["mean_aircraft_per_instance_step"] = simd.agent_steps_per_step;
    j["steps_per_rep"] = o->steps;
    j["reps"] = o->reps;
    j["step_scalar_agent_steps_per_s"] = scalar.agent_steps_per_s;
    j["step_simd_agent_steps_per_s"] = simd.agent_steps_per_s;
    j["simd_over_scalar"] = simd.agent_steps_per_s / scalar.agent_steps_per_s;
    j["step_simd_mean_threads"] = simd.mean_threads;  // core::ThreadTuner: below --threads on a busy core
    auto stage_json = [](const kernels::StageSeconds& st) {
      return nlohmann::json{{"begin_step", st.begin_step}, {"near_pairs", st.near_pairs},
                            {"kinematics", st.kinematics}, {"spawn_exit", st.spawn_exit},
                            {"separation", st.separation}, {"finish_episodes", st.finish},
                            {"observe", st.observe},       {"reward", st.reward}};
    };
    {
      kernels::StageSeconds st =
          bench::measure_stages(sec, o->envs, o->threads, kernels::Impl::kSimd, o->steps, o->seed);
      j["step_stage_seconds"] = stage_json(st);
      j["step_stage_note"] = "seconds summed over threads for one run of steps_per_rep steps, vectorized step";
    }
    if (o->dense_envs > 0 && !o->dense.empty()) {
      // the dense sectors measured full: their rates per agent beside --scenario's, same threads, same
      // run; each with the neighbour grid and with all pairs, from the same warmed state
      nlohmann::json all = nlohmann::json::array();
      int first_slots = 0;
      for (const std::string& name : o->dense) {
        core::Sector dsec = core::build_sector(core::load_scenario(name));
        if (first_slots == 0) first_slots = dsec.n_slot;
        const int envs =
            all.empty() ? o->dense_envs
                        : std::max(16, int(std::lround(double(o->dense_envs) * first_slots / dsec.n_slot / 16.0)) * 16);
        double longest_nm = 0, nominal_kt = std::numeric_limits<double>::infinity();
        for (const auto& r : dsec.routes) longest_nm = std::max(longest_nm, r.length_nm);
        for (const auto& route : dsec.route_kinds)
          for (const auto& [k, p] : route) nominal_kt = std::min(nominal_kt, dsec.kinds[std::size_t(k)].tas_init_kt);
        const int warmup =
            o->dense_warmup >= 0
                ? o->dense_warmup
                : int(std::ceil(1.2 * longest_nm / nominal_kt * 3600.0 / dsec.scenario.decision_interval_s));
        const core::BatchState full = bench::warmed(dsec, envs, o->threads, o->seed, warmup);
        core::Sector other = dsec;  // the other neighbour search
        other.neighbour_grid = !dsec.neighbour_grid;
        auto d = bench::measure_step(full, dsec, o->threads, kernels::Impl::kSimd, o->dense_steps, o->reps);
        auto od = bench::measure_step(full, other, o->threads, kernels::Impl::kSimd, o->dense_steps, o->reps);
        const double grid = dsec.neighbour_grid ? d.agent_steps_per_s : od.agent_steps_per_s;
        const double pairs = dsec.neighbour_grid ? od.agent_steps_per_s : d.agent_steps_per_s;
        all.push_back({{"scenario", dsec.scenario.name},
                       {"envs", envs},
                       {"slots", dsec.n_slot},
                       {"neighbour_search", dsec.neighbour_grid ? "grid" : "all pairs"},
                       {"warmup_steps", warmup},
                       {"steps_per_rep", o->dense_steps},
                       {"substep_s", dsec.scenario.substep_s},
                       {"decision_interval_s", dsec.scenario.decision_interval_s},
                       {"mean_aircraft_in_air", d.agent_steps_per_step},
                       {"step_simd_agent_steps_per_s", d.agent_steps_per_s},
                       {"over_scenario", d.agent_steps_per_s / simd.agent_steps_per_s},
                       {"grid_agent_steps_per_s", grid},
                       {"all_pairs_agent_steps_per_s", pairs},
                       {"grid_over_all_pairs", grid / pairs},
                       {"step_stage_seconds", stage_json(bench::measure_stages(
                                                  full, dsec, o->threads, kernels::Impl::kSimd, o->dense_steps))}});
      }
      j["dense"] = all[0];  // the first (the key earlier versions wrote)
      j["dense_sectors"] = all;
    }
    if (!o->no_learner) {
      // every implementation on the same inputs in this one run; the unsuffixed keys are the default (fp32)
      j["learner_batch"] = o->batch;
      j["bf16_native"] = train::cpu_has_bf16();
      j["bf16_runs"] = train::bf16_runs();
      for (train::NetImpl impl : {train::NetImpl::kEigen, train::NetImpl::kFp32, train::NetImpl::kBf16}) {
        std::string name = train::net_impl_name(impl);
        if (impl == train::NetImpl::kBf16 && !train::bf16_runs()) {  // an AVX2 CPU: nothing to measure
          for (const char* k :
               {"inference_samples_per_s_", "update_samples_per_s_", "inference_gflop_per_s_", "update_gflop_per_s_"})
            j[k + name] = nullptr;
          continue;
        }
        bench::LearnerRates lr = bench::measure_learner(sec, o->batch, o->threads, o->seed, impl);
        j["inference_samples_per_s_" + name] = lr.inference_samples_per_s;
        j["update_samples_per_s_" + name] = lr.update_samples_per_s;
        // forward 154 kFLOP, forward + backward 458 kFLOP per sample (the paper's network)
        j["inference_gflop_per_s_" + name] = lr.inference_samples_per_s * kForwardFlop / 1e9;
        j["update_gflop_per_s_" + name] = lr.update_samples_per_s * kUpdateFlop / 1e9;
      }
      j["inference_samples_per_s"] = j["inference_samples_per_s_fp32"];
      j["update_samples_per_s"] = j["update_samples_per_s_fp32"];
      j["update_fp32_over_eigen"] = double(j["update_samples_per_s_fp32"]) / double(j["update_samples_per_s_eigen"]);
      j["update_bf16_over_eigen"] =
          train::bf16_runs()
              ? nlohmann::json(double(j["update_samples_per_s_bf16"]) / double(j["update_samples_per_s_eigen"]))
              : nlohmann::json();
      {
        // the configuration's own network (the keys above are the paper MLP's)
        bench::LearnerRates lr = bench::measure_learner(cfg_shape, o->batch, o->threads, o->seed, cfg_impl);
        j["config"] = {{"preset", run_cfg.preset},
                       {"encoder", run_cfg.encoder},
                       {"precision", train::net_impl_name(cfg_impl)},
                       {"observation", core::observation_name(csec.scenario.observation)},
                       {"neighbours", csec.scenario.neighbours},
                       {"inference_samples_per_s", lr.inference_samples_per_s},
                       {"update_samples_per_s", lr.update_samples_per_s}};
      }
      if (o->train_iterations > 0) {
        j["train_iterations"] = o->train_iterations;
        j["train_agent_steps_per_s"] = train_rate(o->threads);
        j["config"]["train_agent_steps_per_s"] = j["train_agent_steps_per_s"];
      }
    }
    if (o->safety_envs > 0) {
      // issue 30: how fast a safety run goes, for the rule and for a network of the configuration's
      // shape (its initial weights: what the speed depends on, not what it learned)
      kernels::BaselineController rule(kernels::Baseline::kRule);
      auto r = bench::measure_episodes(sec, rule, o->safety_envs, o->threads, o->seed);
      j["safety"] = {{"envs", o->safety_envs},
                     {"rule_episodes_per_s", r.episodes_per_s},
                     {"rule_agent_steps_per_s", r.agent_steps_per_s}};
      if (!o->no_learner) {
        core::Sector psec = core::build_sector(train::observed_by(sec.scenario, cfg_shape));
        train::Policy pol(cfg_shape, o->threads, cfg_impl);
        train::init_params(cfg_shape, pol.params.data(), o->seed);
        train::PolicyController ctl(pol, true, o->seed);
        auto l = bench::measure_episodes(psec, ctl, o->safety_envs, o->threads, o->seed);
        j["safety"]["policy_episodes_per_s"] = l.episodes_per_s;
        j["safety"]["policy_agent_steps_per_s"] = l.agent_steps_per_s;
      }
    }
    j["omp_wait_policy"] = core::omp_wait_policy();
    if (o->contend) {
      // the same measurements with one core taken: never slower than one thread (issue 31)
      BusyCore busy;
      nlohmann::json k;
      const auto tuned =
          bench::measure_step(sec, o->envs, o->threads, kernels::Impl::kSimd, o->steps, o->reps, o->seed);
      k["step_simd_agent_steps_per_s"] = tuned.agent_steps_per_s;
      k["step_simd_mean_threads"] = tuned.mean_threads;
      k["step_simd_1_thread_agent_steps_per_s"] =
          bench::measure_step(sec, o->envs, 1, kernels::Impl::kSimd, o->steps, o->reps, o->seed).agent_steps_per_s;
      if (!o->no_learner && o->train_iterations > 0) {
        k["train_agent_steps_per_s"] = train_rate(o->threads);
        k["train_1_thread_agent_steps_per_s"] = train_rate(1);
      }
      j["contended"] = k;
    }
    if (o->json) {
      fmt::print("{}\n", j.dump(2));
      return;
    }
    fmt::print(
        "scenario {}, {} instances x {} steps from reset, {} threads, {} s sub-steps, random actions, "
        "{:.1f} aircraft per instance-step (median of {})\n",
        sec.scenario.name, o->envs, o->steps, o->threads, sec.scenario.substep_s, simd.agent_steps_per_step, o->reps);
    fmt::print("  step scalar : {:>14.0f} agent-steps/s\n", scalar.agent_steps_per_s);
    fmt::print("  step simd   : {:>14.0f} agent-steps/s   ({:.2f}x scalar)\n", simd.agent_steps_per_s,
               simd.agent_steps_per_s / scalar.agent_steps_per_s);
    {
      double total = 0;
      for (auto& [k, v] : j["step_stage_seconds"].items()) total += double(v);
      std::string line;
      for (auto& [k, v] : j["step_stage_seconds"].items())
        line += fmt::format(" {} {:.0f} %", k, 100 * double(v) / total);
      fmt::print("  step stages :{}\n", line);
    }
    if (j.contains("dense_sectors")) {
      for (const auto& d : j["dense_sectors"]) {
        fmt::print(
            "  dense sector {} ({} instances, {} slots, {:.0f} aircraft in the air): {:.0f} agent-steps/s, {:.2f}x {} "
            "({}; the grid {:.2f}x all pairs)\n",
            std::string(d["scenario"]), int(d["envs"]), int(d["slots"]), double(d["mean_aircraft_in_air"]),
            double(d["step_simd_agent_steps_per_s"]), double(d["over_scenario"]), sec.scenario.name,
            std::string(d["neighbour_search"]), double(d["grid_over_all_pairs"]));
      }
    }
    if (!o->no_learner) {
      for (const char* name : {"eigen", "fp32", "bf16"}) {
        if (j[fmt::format("inference_samples_per_s_{}", name)].is_null()) {
          fmt::print("  {:<15}: not measured (oneDNN has no bf16 matmul on this CPU)\n", name);
          continue;
        }
        fmt::print("  inference {:<5}: {:>12.0f} samples/s (batch {}, {:.0f} GFLOP/s)\n", name,
                   double(j[fmt::format("inference_samples_per_s_{}", name)]), o->batch,
                   double(j[fmt::format("inference_gflop_per_s_{}", name)]));
        fmt::print("  update {:<5}   : {:>12.0f} samples/s per epoch (forward + backward + Adam, {:.0f} GFLOP/s)\n",
                   name, double(j[fmt::format("update_samples_per_s_{}", name)]),
                   double(j[fmt::format("update_gflop_per_s_{}", name)]));
      }
      const auto& k = j["config"];
      fmt::print("  preset {} ({} encoder, {}): inference {:.0f} samples/s, update {:.0f} samples/s per epoch\n",
                 std::string(k["preset"]), std::string(k["encoder"]), std::string(k["precision"]),
                 double(k["inference_samples_per_s"]), double(k["update_samples_per_s"]));
      if (j.contains("train_agent_steps_per_s"))
        fmt::print(
            "  training     : {:>12.0f} agent-steps/s end to end ({} iterations of preset {}, evaluations included)\n",
            double(j["train_agent_steps_per_s"]), o->train_iterations, std::string(k["preset"]));
    }
    if (j.contains("safety")) {
      const auto& k = j["safety"];
      fmt::print("  safety run  : rule {:.0f} episodes/s ({:.0f} agent-steps/s)", double(k["rule_episodes_per_s"]),
                 double(k["rule_agent_steps_per_s"]));
      if (k.contains("policy_episodes_per_s"))
        fmt::print(", the configuration's network {:.0f} episodes/s ({:.0f} agent-steps/s)",
                   double(k["policy_episodes_per_s"]), double(k["policy_agent_steps_per_s"]));
      fmt::print(" ({} episodes each)\n", o->safety_envs);
    }
    fmt::print("  OpenMP waiting: {}\n", std::string(j["omp_wait_policy"]));
    if (o->contend) {
      const auto& k = j["contended"];
      fmt::print("with one core busy:\n");
      fmt::print("  step simd   : {:>14.0f} agent-steps/s on up to {} threads ({:.2f} on average), {:.0f} on 1\n",
                 double(k["step_simd_agent_steps_per_s"]), o->threads, double(k["step_simd_mean_threads"]),
                 double(k["step_simd_1_thread_agent_steps_per_s"]));
      if (k.contains("train_agent_steps_per_s"))
        fmt::print("  training    : {:>14.0f} agent-steps/s on {} threads, {:.0f} on 1\n",
                   double(k["train_agent_steps_per_s"]), o->threads, double(k["train_1_thread_agent_steps_per_s"]));
    }
  });
}

}  // namespace airlane::tools
