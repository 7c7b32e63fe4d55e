#include "output/svg.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace airlane::output {

namespace {

std::string escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else if (c == '"')
      o += "&quot;";
    else
      o += c;
  }
  return o;
}

// about five round tick values covering [lo, hi]
std::vector<double> ticks(double lo, double hi) {
  double span = hi - lo;
  double step = std::pow(10.0, std::floor(std::log10(span / 5)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (span / (step * m) <= 6) {
      step *= m;
      break;
    }
  }
  std::vector<double> t;
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * span; v += step) t.push_back(v);
  return t;
}

}  // namespace

std::vector<double> rolling_mean(const std::vector<double>& v, int window) {
  std::vector<double> out(v.size());
  double sum = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    sum += v[i];
    if (i >= std::size_t(window)) sum -= v[i - window];
    out[i] = sum / double(std::min<std::size_t>(i + 1, window));
  }
  return out;
}

std::string line_chart_svg(const std::string& title, const std::string& xlabel, const std::string& ylabel,
                           const std::vector<Series>& series, int width, int height) {
  return svg_document({Chart{title, xlabel, ylabel, series}}, width, height);
}

std::string svg_document(const std::vector<Chart>& charts, int width, int height) {
  std::string o = fmt::format(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" "
      "height=\"{}\" viewBox=\"0 0 {} {}\" font-family=\"sans-serif\" font-size=\"12\">\n"
      "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
      width, height * int(charts.size()), width, height * int(charts.size()));
  for (std::size_t k = 0; k < charts.size(); ++k) {
    o += fmt::format("<g class=\"chart\" transform=\"translate(0,{})\">\n", height * int(k));
    o += chart_group(charts[k], width, height);
    o += "</g>\n";
  }
  o += "</svg>\n";
  return o;
}

std::string chart_group(const Chart& chart, int width, int height) {
  const std::string& title = chart.title;
  const std::string& xlabel = chart.xlabel;
  const std::string& ylabel = chart.ylabel;
  const std::vector<Series>& series = chart.series;
  const double ml = 70, mr = 20, mt = 40, mb = 50;
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const auto& s : series) {
    for (double v : s.x) x0 = std::min(x0, v), x1 = std::max(x1, v);
    for (double v : s.y)
      if (std::isfinite(v)) y0 = std::min(y0, v), y1 = std::max(y1, v);
  }
  if (!std::isfinite(x0)) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  if (x1 <= x0) x1 = x0 + 1;
  if (y1 <= y0) y1 = y0 + 1, y0 = y0 - 1;
  double pad = 0.05 * (y1 - y0);
  y0 -= pad;
  y1 += pad;
  const double pw = width - ml - mr, ph = height - mt - mb;
  auto px = [&](double v) { return ml + (v - x0) / (x1 - x0) * pw; };
  auto py = [&](double v) { return mt + (y1 - v) / (y1 - y0) * ph; };
  std::string o = fmt::format("<text x=\"{}\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">{}</text>\n", width / 2,
                              escape(title));
  o += fmt::format("<g class=\"axes\" stroke=\"#333\" fill=\"none\"><path d=\"M{:.1f},{:.1f}V{:.1f}H{:.1f}\"/></g>\n",
                   ml, mt, mt + ph, ml + pw);
  for (double t : ticks(x0, x1)) {
    o += fmt::format(
        "<g class=\"tick\"><path d=\"M{:.1f},{:.1f}v5\" stroke=\"#333\"/><text x=\"{:.1f}\" y=\"{:.1f}\" "
        "text-anchor=\"middle\">{:g}</text></g>\n",
        px(t), mt + ph, px(t), mt + ph + 18, t);
  }
  for (double t : ticks(y0, y1)) {
    o += fmt::format(
        "<g class=\"tick\"><path d=\"M{:.1f},{:.1f}h-5\" stroke=\"#333\"/><path d=\"M{:.1f},{:.1f}h{:.1f}\" "
        "stroke=\"#eee\"/><text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\">{:g}</text></g>\n",
        ml, py(t), ml, py(t), pw, ml - 8, py(t) + 4, t);
  }
  o += fmt::format("<text x=\"{:.1f}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", ml + pw / 2, height - 10,
                   escape(xlabel));
  o += fmt::format("<text transform=\"translate(16,{:.1f}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
                   mt + ph / 2, escape(ylabel));
  int k = 0;
  for (const auto& s : series) {
    std::string d;
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.y[i])) continue;
      d += fmt::format("{}{:.1f},{:.1f}", d.empty() ? "M" : "L", px(s.x[i]), py(s.y[i]));
    }
    o += fmt::format(
        "<path class=\"series\" data-name=\"{}\" data-points=\"{}\" d=\"{}\" fill=\"none\" stroke=\"{}\" "
        "stroke-width=\"{}\" stroke-opacity=\"{}\"/>\n",
        escape(s.name), s.x.size(), d, s.color, s.width, s.opacity);
    double ly = mt + 14 + 16 * k++;
    o += fmt::format(
        "<g class=\"legend\"><path d=\"M{:.1f},{:.1f}h20\" stroke=\"{}\" stroke-width=\"3\"/><text x=\"{:.1f}\" "
        "y=\"{:.1f}\">{}</text></g>\n",
        ml + pw - 200, ly, s.color, ml + pw - 175, ly + 4, escape(s.name));
  }
  return o;
}

}  // namespace airlane::output
