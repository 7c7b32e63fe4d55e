#include "train/runlog.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/io.hpp"
#include "output/svg.hpp"

namespace airlane::train {

namespace {

constexpr const char* kEpisodesHeader = "iteration,env,episode,goals,conflicted,los_pairs,spawned,delay_s";

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string f;
  while (std::getline(ss, f, ',')) out.push_back(f);
  return out;
}

// rows of a CSV as name -> value maps in column order, the header checked against `want`; a file
// of an older airlane, whose header is the leading columns of `want`, reads its missing ones as nan
template <class F>
void read_rows(const std::string& path, const std::string& want_header, F&& row) {
  std::stringstream in(core::read_file(path));
  std::string line;
  std::getline(in, line);
  if (line != want_header && want_header.rfind(line + ",", 0) != 0)
    throw core::InputError(fmt::format("{}: line 1: unexpected header (not written by this airlane)", path));
  const std::size_t have = split(line).size(), want = split(want_header).size();
  for (int no = 2; std::getline(in, line); ++no) {
    if (line.empty()) continue;
    std::vector<std::string> f = split(line);
    if (f.size() != have) throw core::InputError(fmt::format("{}: line {}: expected {} columns", path, no, have));
    f.resize(want, "nan");
    try {
      row(f);
    } catch (const std::logic_error&) {
      throw core::InputError(fmt::format("{}: line {}: expected numbers", path, no));
    }
  }
}

std::string learning_curve(const std::string& scenario, const std::vector<double>& goals, int total) {
  std::vector<double> x(goals.size());
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = double(i + 1);
  output::Series raw{"goals per episode", x, goals, "#9ecae1", 1.0, 0.6};
  output::Series mean{"30-episode rolling mean", x, output::rolling_mean(goals, 30), "#08519c", 2.0, 1.0};
  return output::line_chart_svg(fmt::format("{}: goals per training episode (of {})", scenario, total),
                                "training episode", "goals (aircraft exited without LOS)", {raw, mean});
}

}  // namespace

std::string RunLog::metrics_header() {
  std::string h;
#define AIRLANE_NAME(name, spec) h += (h.empty() ? "" : ",") + std::string(#name);
  AIRLANE_METRICS_COLUMNS(AIRLANE_NAME)
#undef AIRLANE_NAME
  return h;
}

std::string RunLog::metrics_line(const MetricsRow& r) {
  std::string s;
#define AIRLANE_FMT(name, spec) s += (s.empty() ? "" : ",") + fmt::format(spec, r.name);
  AIRLANE_METRICS_COLUMNS(AIRLANE_FMT)
#undef AIRLANE_FMT
  return s;
}

void RunLog::load(const std::string& dir, int64_t upto) {
  metrics.clear();
  episodes.clear();
  read_rows(dir + "/metrics.csv", metrics_header(), [&](const std::vector<std::string>& f) {
    MetricsRow r;
    std::size_t k = 0;
#define AIRLANE_PARSE(name, spec) r.name = std::stod(f[k++]);
    AIRLANE_METRICS_COLUMNS(AIRLANE_PARSE)
#undef AIRLANE_PARSE
    if (r.iteration <= double(upto)) metrics.push_back(r);
  });
  read_rows(dir + "/episodes.csv", kEpisodesHeader, [&](const std::vector<std::string>& f) {
    EpisodeRow e{std::stoll(f[0]), std::stoi(f[1]), std::stoi(f[2]), std::stoi(f[3]),
                 std::stoi(f[4]),  std::stoi(f[5]), std::stoi(f[6]), std::stod(f[7])};
    if (e.iteration <= upto) episodes.push_back(e);
  });
}

void RunLog::write(const std::string& dir, const std::string& scenario, int aircraft_per_episode) const {
  std::string m = metrics_header() + "\n", e = std::string(kEpisodesHeader) + "\n";
  std::vector<double> goals;
  for (const auto& r : metrics) m += metrics_line(r) + "\n";
  for (const auto& r : episodes) {
    e += fmt::format("{},{},{},{},{},{},{},{:.3f}\n", r.iteration, r.env, r.episode, r.goals, r.conflicted, r.los_pairs,
                     r.spawned, r.delay_s);
    goals.push_back(r.goals);
  }
  core::write_file_atomic(dir + "/metrics.csv", m);
  core::write_file_atomic(dir + "/episodes.csv", e);
  core::write_file_atomic(dir + "/curve.svg", learning_curve(scenario, goals, aircraft_per_episode));
}

std::string progress_line(const MetricsRow& r, std::size_t episodes, double remaining_s) {
  // whole seconds first, so that 239.6 s reads 4:00, not 3:60
  const long eta_s = std::isfinite(remaining_s) ? std::lround(std::max(0.0, remaining_s)) : -1;
  return fmt::format(
      "iter {:>5} | episodes {:>6} | {:>6.2f} M agent-steps/s | goals {:>6} | LOS rate {:>6} | eval {:>6} | ETA {:>7}",
      int64_t(r.iteration), episodes, r.agent_steps_per_s / 1e6,
      std::isnan(r.mean_goals) ? std::string("-") : fmt::format("{:.2f}", r.mean_goals),
      r.episodes > 0 ? fmt::format("{:.2f}%", 100 * r.los_rate) : std::string("-"),
      std::isnan(r.eval_goals) ? std::string("-") : fmt::format("{:.2f}", r.eval_goals),
      eta_s < 0 ? std::string("-") : fmt::format("{}:{:02}", eta_s / 60, eta_s % 60));
}

}  // namespace airlane::train
