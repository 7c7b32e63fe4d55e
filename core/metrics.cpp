#include "core/metrics.hpp"

#include <algorithm>
#include <cmath>

namespace airlane::core {

MetricSummary summarize(const std::string& name, std::vector<double> v) {
  MetricSummary s;
  s.name = name;
  if (v.empty()) return s;
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / double(v.size());
  double ss = 0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.std = v.size() > 1 ? std::sqrt(ss / double(v.size())) : 0.0;  // population std, as numpy's default
  std::sort(v.begin(), v.end());
  std::size_t n = v.size();
  s.median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  s.min = v.front();
  s.max = v.back();
  return s;
}

}  // namespace airlane::core
