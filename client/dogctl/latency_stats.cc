#include "client/dogctl/latency_stats.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace dog::dogctl {
namespace {

double SortedPercentile(std::span<const double> sorted, double p) {
  if (sorted.empty()) return 0.0;
  p = std::clamp(p, 0.0, 100.0);
  const double n = static_cast<double>(sorted.size());
  // ceil(p/100 * n) with p/100*n computed to avoid 0.29*100 = 28.999... rounding up wrongly.
  double rank = std::ceil(p * n / 100.0 - 1e-9);
  std::size_t index = rank < 1.0 ? 0 : static_cast<std::size_t>(rank) - 1;
  return sorted[std::min(index, sorted.size() - 1)];
}

}  // namespace

double Percentile(std::span<const double> samples, double p) {
  std::vector<double> sorted(samples.begin(), samples.end());
  std::sort(sorted.begin(), sorted.end());
  return SortedPercentile(sorted, p);
}

double LatencyStats::Quantile(double p) {
  if (!sorted_) {
    std::sort(samples_.begin(), samples_.end());
    sorted_ = true;
  }
  return SortedPercentile(samples_, p);
}

double LatencyStats::Max() { return Quantile(100.0); }

double LatencyStats::Mean() const {
  if (samples_.empty()) return 0.0;
  return std::accumulate(samples_.begin(), samples_.end(), 0.0) /
         static_cast<double>(samples_.size());
}

}  // namespace dog::dogctl
