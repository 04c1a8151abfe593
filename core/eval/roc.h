// Receiver operating characteristic of a binary classifier (thesis §2.6): the true positive rate
// against the false positive rate while a score threshold sweeps the whole score range. The
// definition is the one of training/dogtrain/metrics.py (roc_curve, auc) so that the training
// pipeline and dogctl eval report the same numbers. Stateless and thread-safe.
#ifndef DOG_CORE_EVAL_ROC_H_
#define DOG_CORE_EVAL_ROC_H_

#include <cstdint>
#include <span>
#include <vector>

namespace dog::eval {

// One point per distinct score, thresholds descending, preceded by (0, 0) at threshold +inf.
// Point k counts a sample as positive when score >= thresholds[k]. With no positives the TPR is
// 0 everywhere, with no negatives the FPR is 0 everywhere (as metrics.py).
struct RocCurve {
  std::vector<double> fpr;
  std::vector<double> tpr;
  std::vector<double> thresholds;
  int64_t positives = 0;
  int64_t negatives = 0;
};

// `positive` has one entry per score (non-zero = positive class); sizes must match (aborts
// otherwise: a caller bug). NaN scores are not allowed (callers validate their inputs).
RocCurve ComputeRoc(std::span<const float> scores, std::span<const uint8_t> positive);

// Area under the curve by the trapezoidal rule over its points (numpy.trapz(tpr, fpr)).
double Auc(const RocCurve& curve);

// At most `max_points` points of `curve` for plotting and reports: the first and last point and
// evenly spaced points in between (by index); the curve itself when it is small enough.
RocCurve Downsample(const RocCurve& curve, int max_points);

}  // namespace dog::eval

#endif  // DOG_CORE_EVAL_ROC_H_
