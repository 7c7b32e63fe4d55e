// `airlane render`: one episode as a self-contained HTML radar replay
#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "core/atmosphere.hpp"
#include "core/io.hpp"
#include "core/scenario.hpp"
#include "tools/commands.hpp"

namespace airlane::tools {

std::string_view render_template();  // tools/assets/render.html, embedded by CMake

namespace {

using nlohmann::json;

struct Recorder {
  const core::Sector& sec;
  json frames = json::array();
  bool finished = false;
  explicit Recorder(const core::Sector& s) : sec(s) {}

  static json metrics(const core::EpisodeMetrics& m) {
    return json::array({m.spawned, m.exited + m.removed, m.goals, m.conflicted, m.los_pairs});
  }
  // aircraft of instance 0 in the air now: [id, x, y, cas, action (filled by the next step), los]
  json aircraft(const core::BatchState& b) const {
    json ac = json::array();
    for (int s = 0; s < b.n_slot; ++s) {
      std::size_t i = b.slot_index(s, 0);
      if (b.active[i] == 0.0f) continue;
      double cas = core::tas_to_cas_kt(b.tas[i], sec.scenario.flight_level);
      ac.push_back(json::array({b.ac_id[i], std::round(b.x[i] * 1000) / 1000, std::round(b.y[i] * 1000) / 1000,
                                std::round(cas * 10) / 10, 1, 0}));
    }
    return ac;
  }
  void start(const core::BatchState& b) {
    frames.push_back({{"t", 0.0}, {"ac", aircraft(b)}, {"m", metrics(b.current[0])}});
  }
  // after each step: the action flown and LOS of the step go on the frame it started from
  void on_step(const core::BatchState& b, const int32_t* actions) {
    if (finished) return;
    json& f = frames.back();
    for (int s = 0; s < b.n_slot; ++s) {
      std::size_t i = b.slot_index(s, 0);
      if (b.acted[i] == 0.0f) continue;
      int id = b.departed[i] != 0.0f ? b.dep_ac_id[i] : b.ac_id[i];
      for (auto& a : f["ac"]) {
        if (a[0] == id) {
          a[4] = actions[i];
          a[5] = int(b.los_step[i]);
        }
      }
    }
    if (b.episode_done[0]) {
      frames.push_back({{"t", b.t_end_s[0]}, {"ac", json::array()}, {"m", metrics(b.finished[0])}});
      finished = true;
    } else {
      frames.push_back({{"t", b.t_end_s[0]}, {"ac", aircraft(b)}, {"m", metrics(b.current[0])}});
    }
  }
};

}  // namespace

void add_render(CLI::App& app) {
  struct Opts {
    std::string scenario = "case1", policy, baseline, out;
    uint64_t seed = 0;
    bool sample = false;
  };
  auto o = std::make_shared<Opts>();
  auto* c = app.add_subcommand("render", "replay one episode as a self-contained HTML radar view");
  c->add_option("--scenario", o->scenario, "case1 | case2 | ... | FILE.json")->capture_default_str();
  auto* pol = c->add_option("--policy", o->policy, "checkpoint file");
  c->add_option("--baseline", o->baseline, "hold | random | rule")->excludes(pol);
  c->add_option("--seed", o->seed, "the episode: instance 0 of this seed, as in airlane sim --envs 1")->capture_default_str();
  c->add_flag("--sample", o->sample, "a learned policy samples its actions (default: greedy)");
  c->add_option("-o,--out", o->out, "output .html")->required();
  c->callback([o] {
    core::Sector sec = core::build_sector(core::load_scenario(o->scenario));
    std::string name = !o->policy.empty() ? o->policy : (o->baseline.empty() ? "rule" : o->baseline);
    auto ctl = make_controller(name, sec, !o->sample, o->seed);
    Recorder rec(sec);
    kernels::RunOptions ro;
    ro.envs = 1;
    ro.episodes = 1;
    ro.seed = o->seed;
    // the first hook call follows the first step; the initial frame comes from a fresh batch
    core::BatchState b0;
    kernels::init_batch(b0, sec, 1, o->seed);
    rec.start(b0);
    kernels::run_episodes(sec, *ctl, ro, [&](const core::BatchState& b, const int32_t* a) { rec.on_step(b, a); });
    json routes = json::array();
    for (const auto& r : sec.scenario.routes) {
      json pts = json::array();
      for (const auto& p : r.waypoints) pts.push_back({p.x_nm, p.y_nm});
      routes.push_back({{"name", r.name}, {"points", pts}});
    }
    json cps = json::array();
    for (const auto& cp : sec.conflict_points) cps.push_back({{"label", cp.label}, {"x", cp.x_nm}, {"y", cp.y_nm}, {"merge", cp.merge}});
    json data = {{"scenario", sec.scenario.name}, {"controller", name}, {"seed", o->seed},
                 {"separation_nm", sec.scenario.separation_nm}, {"decision_interval_s", sec.scenario.decision_interval_s},
                 {"routes", routes}, {"conflict_points", cps}, {"frames", rec.frames}};
    std::string js = data.dump();
    // never let user-provided names close the script element
    for (std::size_t p = js.find("</"); p != std::string::npos; p = js.find("</", p + 2)) js.replace(p, 2, "<\\/");
    std::string html(render_template());
    const std::string marker = "/*AIRLANE_DATA*/null";
    html.replace(html.find(marker), marker.size(), js);
    core::write_file_atomic(o->out, html);
    fmt::print("wrote {} ({} frames, {} s)\n", o->out, rec.frames.size(), rec.frames.back()["t"].get<double>());
  });
}

}  // namespace airlane::tools
