// Latency samples and their percentiles (nearest-rank definition), for replay and bench
// summaries.
#ifndef DOG_CLIENT_DOGCTL_LATENCY_STATS_H_
#define DOG_CLIENT_DOGCTL_LATENCY_STATS_H_

#include <cstddef>
#include <span>
#include <vector>

namespace dog::dogctl {

// Nearest-rank percentile of `samples` (any order): the smallest sample such that at least
// p percent of the samples are <= it, i.e. sorted[ceil(p / 100 * n) - 1]; p = 0 gives the
// minimum, p = 100 the maximum. Returns 0 for no samples. p is clamped to [0, 100].
double Percentile(std::span<const double> samples, double p);

// Collects samples; not thread-safe.
class LatencyStats {
 public:
  void Add(double value) {
    samples_.push_back(value);
    sorted_ = false;
  }
  std::size_t count() const { return samples_.size(); }
  // Same definition as Percentile(); sorts lazily.
  double Quantile(double p);
  double Max();
  double Mean() const;

 private:
  std::vector<double> samples_;
  bool sorted_ = true;
};

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_LATENCY_STATS_H_
