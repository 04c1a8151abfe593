#include "core/eval/roc.h"

#include <algorithm>
#include <cstdlib>
#include <limits>
#include <numeric>

namespace dog::eval {

RocCurve ComputeRoc(std::span<const float> scores, std::span<const uint8_t> positive) {
  if (scores.size() != positive.size()) std::abort();
  const std::size_t n = scores.size();
  std::vector<uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  // Descending score; stable so equal scores keep input order (as numpy's mergesort), although
  // the curve does not depend on the order within a group of equal scores.
  std::stable_sort(order.begin(), order.end(),
                   [&](uint32_t a, uint32_t b) { return scores[a] > scores[b]; });
  RocCurve curve;
  for (uint8_t p : positive) (p != 0 ? curve.positives : curve.negatives) += 1;
  curve.fpr.push_back(0.0);
  curve.tpr.push_back(0.0);
  curve.thresholds.push_back(std::numeric_limits<double>::infinity());
  int64_t tp = 0, fp = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const uint32_t k = order[i];
    (positive[k] != 0 ? tp : fp) += 1;
    // A point after the last sample of each group of equal scores.
    if (i + 1 < n && scores[order[i + 1]] == scores[k]) continue;
    curve.tpr.push_back(curve.positives > 0 ? static_cast<double>(tp) / curve.positives : 0.0);
    curve.fpr.push_back(curve.negatives > 0 ? static_cast<double>(fp) / curve.negatives : 0.0);
    curve.thresholds.push_back(scores[k]);
  }
  return curve;
}

double Auc(const RocCurve& curve) {
  double area = 0.0;
  for (std::size_t i = 1; i < curve.fpr.size(); ++i) {
    area += (curve.fpr[i] - curve.fpr[i - 1]) * (curve.tpr[i] + curve.tpr[i - 1]) / 2.0;
  }
  return area;
}

RocCurve Downsample(const RocCurve& curve, int max_points) {
  const std::size_t n = curve.fpr.size();
  if (max_points < 2 || n <= static_cast<std::size_t>(max_points)) return curve;
  RocCurve out;
  out.positives = curve.positives;
  out.negatives = curve.negatives;
  const std::size_t m = static_cast<std::size_t>(max_points);
  for (std::size_t j = 0; j < m; ++j) {
    const std::size_t i = j * (n - 1) / (m - 1);
    out.fpr.push_back(curve.fpr[i]);
    out.tpr.push_back(curve.tpr[i]);
    out.thresholds.push_back(curve.thresholds[i]);
  }
  return out;
}

}  // namespace dog::eval
