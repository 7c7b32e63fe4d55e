#include "output/replay.hpp"

#include <cmath>
#include <string_view>

#include "core/atmosphere.hpp"

namespace airlane::output {

std::string_view render_template();  // output/assets/render.html, embedded by CMake

namespace {

using nlohmann::json;

json metrics(const core::EpisodeMetrics& m) {
  return json::array({m.spawned, m.exited + m.removed, m.goals, m.conflicted, m.los_pairs});
}

}  // namespace

// aircraft of instance 0 in the air now: [id, x, y, cas, action (filled by the next step), los]
json ReplayRecorder::aircraft(const core::BatchState& b) const {
  json ac = json::array();
  for (int s = 0; s < b.n_slot; ++s) {
    std::size_t i = b.slot_index(s, 0);
    if (b.active[i] == 0.0f) continue;
    double cas = core::tas_to_cas_kt(b.tas[i], sec_.scenario.flight_level);
    ac.push_back(json::array({b.ac_id[i], std::round(b.x[i] * 1000) / 1000, std::round(b.y[i] * 1000) / 1000,
                              std::round(cas * 10) / 10, 1, 0}));
  }
  return ac;
}

void ReplayRecorder::start(const core::BatchState& b) {
  frames_ = json::array({{{"t", 0.0}, {"ac", aircraft(b)}, {"m", metrics(b.current[0])}}});
  finished_ = false;
}

void ReplayRecorder::on_step(const core::BatchState& b, const int32_t* actions) {
  if (finished_ || frames_.empty()) return;
  json& f = frames_.back();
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
    frames_.push_back({{"t", b.t_end_s[0]}, {"ac", json::array()}, {"m", metrics(b.finished[0])}});
    finished_ = true;
  } else {
    frames_.push_back({{"t", b.t_end_s[0]}, {"ac", aircraft(b)}, {"m", metrics(b.current[0])}});
  }
}

double ReplayRecorder::end_s() const { return frames_.empty() ? 0.0 : frames_.back()["t"].get<double>(); }

std::string ReplayRecorder::html(const std::string& controller, uint64_t seed) const {
  json routes = json::array();
  for (const auto& r : sec_.scenario.routes) {
    json pts = json::array();
    for (const auto& p : r.waypoints) pts.push_back({p.x_nm, p.y_nm});
    routes.push_back({{"name", r.name}, {"points", pts}});
  }
  json cps = json::array();
  for (const auto& cp : sec_.conflict_points)
    cps.push_back({{"label", cp.label}, {"x", cp.x_nm}, {"y", cp.y_nm}, {"merge", cp.merge}});
  json data = {{"scenario", sec_.scenario.name},
               {"controller", controller},
               {"seed", seed},
               {"separation_nm", sec_.scenario.separation_nm},
               {"decision_interval_s", sec_.scenario.decision_interval_s},
               {"routes", routes},
               {"conflict_points", cps},
               {"frames", frames_}};
  std::string js = data.dump();
  // never let user-provided names close the script element
  for (std::size_t p = js.find("</"); p != std::string::npos; p = js.find("</", p + 2)) js.replace(p, 2, "<\\/");
  std::string page(render_template());
  const std::string marker = "/*AIRLANE_DATA*/null";
  page.replace(page.find(marker), marker.size(), js);
  return page;
}

}  // namespace airlane::output
