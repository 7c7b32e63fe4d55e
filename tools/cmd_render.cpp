// `airlane render`: one episode as a self-contained HTML radar replay
#include <fmt/format.h>

#include "core/io.hpp"
#include "core/scenario.hpp"
#include "tools/commands.hpp"
#include "tools/replay.hpp"

namespace airlane::tools {

void add_render(CLI::App& app) {
  struct Opts {
    std::string scenario = "case1", policy, baseline, out, uncertainty;
    uint64_t seed = 0;
    bool sample = false;
  };
  auto o = std::make_shared<Opts>();
  auto* c = app.add_subcommand("render", "replay one episode as a self-contained HTML radar view");
  c->add_option("--scenario", o->scenario, "case1 | case2 | ... | FILE.json")->capture_default_str();
  auto* pol = c->add_option("--policy", o->policy, "checkpoint or exported .safetensors file");
  c->add_option("--baseline", o->baseline, "hold | random | rule")->excludes(pol);
  c->add_option("--seed", o->seed, "the episode: instance 0 of this seed, as in airlane sim --envs 1")->capture_default_str();
  c->add_flag("--sample", o->sample, "a learned policy samples its actions (default: greedy)");
  add_uncertainty_option(c, o->uncertainty);
  c->add_option("-o,--out", o->out, "output .html")->required();
  c->callback([o] {
    std::string name = !o->policy.empty() ? o->policy : (o->baseline.empty() ? "rule" : o->baseline);
    auto [sec, ctl] = make_flight(name, in_world(core::load_scenario(o->scenario), o->uncertainty), !o->sample, o->seed);
    ReplayRecorder rec(sec);
    kernels::RunOptions ro;
    ro.envs = 1;
    ro.episodes = 1;
    ro.seed = o->seed;
    // the first hook call follows the first step; the initial frame comes from a fresh batch
    core::BatchState b0;
    kernels::init_batch(b0, sec, 1, o->seed);
    rec.start(b0);
    kernels::run_episodes(sec, *ctl, ro, [&](const core::BatchState& b, const int32_t* a) { rec.on_step(b, a); });
    std::string html = rec.html(name, o->seed);
    core::write_file_atomic(o->out, html);
    fmt::print("wrote {} ({} frames, {} s)\n", o->out, rec.frames().size(), rec.end_s());
  });
}

}  // namespace airlane::tools
