// `airlane plot`: learning curves of one or more runs, overlaid
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/io.hpp"
#include "output/svg.hpp"
#include "tools/commands.hpp"

namespace airlane::tools {

namespace {

// columns of a CSV by header name
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  int col(const std::string& name, const std::string& path) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return int(i);
    throw core::IoError(fmt::format("{}: no column \"{}\"", path, name));
  }
};

Csv read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::IoError(fmt::format("{}: cannot open file", path));
  Csv c;
  std::string line, cell;
  std::getline(in, line);
  std::stringstream hs(line);
  while (std::getline(hs, cell, ',')) c.header.push_back(cell);
  int n = 1;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    std::vector<double> row;
    std::stringstream ss(line);
    while (std::getline(ss, cell, ',')) {
      try {
        row.push_back(cell == "nan" ? NAN : std::stod(cell));
      } catch (const std::exception&) {
        throw core::IoError(fmt::format("{}: line {}: expected a number, got \"{}\"", path, n, cell));
      }
    }
    if (row.size() != c.header.size()) {
      throw core::IoError(fmt::format("{}: line {}: {} fields, expected {}", path, n, row.size(), c.header.size()));
    }
    c.rows.push_back(row);
  }
  return c;
}

}  // namespace

void add_plot(CLI::App& app) {
  auto runs = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>();
  auto* c = app.add_subcommand("plot", "learning curves (goals, LOS rate, agent-steps/s) of runs, overlaid, as SVG");
  c->add_option("RUNS", *runs, "run directories (with metrics.csv and episodes.csv)")->required();
  c->add_option("-o,--out", *out, "output .svg")->required();
  c->callback([runs, out] {
    tools::Chart goals{"goals per training episode (30-episode rolling mean)", "training episode", "goals", {}};
    tools::Chart los{"LOS rate per iteration", "iteration", "conflicted aircraft / spawned", {}};
    tools::Chart speed{"training throughput", "iteration", "agent-steps/s", {}};
    int k = 0;
    for (const auto& dir : *runs) {
      std::string name = std::filesystem::path(dir).filename().string();
      if (name.empty()) name = dir;
      std::string color = series_color(k++);
      Csv ep = read_csv(dir + "/episodes.csv");
      Csv me = read_csv(dir + "/metrics.csv");
      std::vector<double> x, g;
      int gc = ep.col("goals", dir + "/episodes.csv");
      for (std::size_t i = 0; i < ep.rows.size(); ++i) {
        x.push_back(double(i + 1));
        g.push_back(ep.rows[i][gc]);
      }
      goals.series.push_back({name, x, tools::rolling_mean(g, 30), color, 2.0, 1.0});
      std::vector<double> it, lr, sp;
      int ic = me.col("iteration", dir + "/metrics.csv"), lc = me.col("los_rate", dir + "/metrics.csv"),
          sc = me.col("agent_steps_per_s", dir + "/metrics.csv");
      for (const auto& r : me.rows) {
        it.push_back(r[ic]);
        lr.push_back(r[lc]);
        sp.push_back(r[sc]);
      }
      los.series.push_back({name, it, lr, color, 1.5, 1.0});
      speed.series.push_back({name, it, sp, color, 1.5, 1.0});
    }
    write_output(*out, tools::svg_document({goals, los, speed}));
    fmt::print("wrote {}\n", *out);
  });
}

}  // namespace airlane::tools
