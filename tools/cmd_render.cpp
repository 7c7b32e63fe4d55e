// `airlane render`: one episode as a self-contained HTML radar replay
#include <fmt/format.h>

#include "core/io.hpp"
#include "core/scenario.hpp"
#include "output/replay.hpp"
#include "tools/commands.hpp"

namespace airlane::tools {

void add_render(CLI::App& app) {
  struct Opts {
    std::string scenario = "case1", policy, baseline, out, uncertainty, shield;
    uint64_t seed = 0;
    int instance = 0, episode = 0;
    bool sample = false;
  };
  auto o = std::make_shared<Opts>();
  auto* c = app.add_subcommand("render", "replay one episode as a self-contained HTML radar view");
  c->add_option("--scenario", o->scenario, "case1 | case2 | ... | FILE.json")->capture_default_str();
  auto* pol = c->add_option("--policy", o->policy, "checkpoint or exported .safetensors file");
  c->add_option("--baseline", o->baseline, "hold | random | rule")->excludes(pol);
  c->add_option("--seed", o->seed, "the episode: instance 0 of this seed, as in airlane sim --envs 1")
      ->capture_default_str();
  c->add_option("--instance", o->instance, "the instance of a larger run (e.g. a safety run's worst encounter)")
      ->check(CLI::Range(0, (1 << 30)))
      ->capture_default_str();
  c->add_option("--episode", o->episode, "that instance's episode (0 = its first)")
      ->check(CLI::Range(0, (1 << 30)))
      ->capture_default_str();
  c->add_flag("--sample", o->sample, "a learned policy samples its actions (default: greedy)");
  add_uncertainty_option(c, o->uncertainty);
  add_shield_option(c, o->shield);
  c->add_option("-o,--out", o->out, "output .html")->required();
  c->callback([o] {
    std::string name = !o->policy.empty() ? o->policy : (o->baseline.empty() ? "rule" : o->baseline);
    auto [sec, ctl] = make_flight(name, in_world(core::load_scenario(o->scenario), o->uncertainty), !o->sample, o->seed,
                                  train::NetImpl::kFp32, o->shield);
    ReplayRecorder rec(sec);
    kernels::RunOptions ro;
    ro.envs = 1;
    ro.first_env = o->instance;  // the instance's own random draws, as in the larger batch
    ro.episodes = o->episode + 1;
    ro.seed = o->seed;
    // the first hook call follows the first step; the initial frame comes from a fresh batch, or
    // for a later episode from the state the reset left
    core::BatchState b0;
    kernels::init_batch(b0, sec, 1, o->seed, o->instance);
    if (o->episode == 0) rec.start(b0);
    int before = 0;  // the episode the step began in
    kernels::run_episodes(sec, *ctl, ro, [&](const core::BatchState& b, const int32_t* a) {
      if (before == o->episode) rec.on_step(b, a);
      if (b.episode[0] == o->episode && before == o->episode - 1) rec.start(b);
      before = b.episode[0];
    });
    std::string html = rec.html(name, o->seed);
    write_output(o->out, html);
    fmt::print("wrote {} ({} frames, {} s)\n", o->out, rec.frames().size(), rec.end_s());
  });
}

}  // namespace airlane::tools
