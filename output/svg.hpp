// A small SVG line chart: axes with ticks, units, a legend; one <path> per series.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

namespace airlane::output {

struct Series {
  std::string name;
  std::vector<double> x, y;
  std::string color = "#1f77b4";
  double width = 1.5;
  double opacity = 1.0;
};

struct Chart {
  std::string title, xlabel, ylabel;
  std::vector<Series> series;
};
// charts stacked vertically in one document, each width x height
std::string svg_document(const std::vector<Chart>& charts, int width = 720, int height = 360);
std::string chart_group(const Chart& chart, int width, int height);
std::string line_chart_svg(const std::string& title, const std::string& xlabel, const std::string& ylabel,
                           const std::vector<Series>& series, int width = 720, int height = 360);
// rolling mean over the last `window` values (shorter at the start)
std::vector<double> rolling_mean(const std::vector<double>& v, int window);

// the k-th series' colour (a fixed cycle of six, so overlaid runs keep their colours across plots)
inline const char* series_color(std::size_t k) {
  static const char* const kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};
  return kColors[k % 6];
}

}  // namespace airlane::output
