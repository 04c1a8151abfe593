// Confusion counts and accuracy / precision / recall / F1 of the dynamic class, as
// training/dogtrain/metrics.py (classification_metrics): undefined ratios are 0.
#ifndef DOG_CORE_EVAL_CLASSIFICATION_H_
#define DOG_CORE_EVAL_CLASSIFICATION_H_

#include <cstdint>

namespace dog::eval {

struct Confusion {
  int64_t tp = 0;
  int64_t fp = 0;
  int64_t fn = 0;
  int64_t tn = 0;

  void Add(bool predicted, bool truth) {
    if (predicted) {
      (truth ? tp : fp) += 1;
    } else {
      (truth ? fn : tn) += 1;
    }
  }
  void Merge(const Confusion& o) {
    tp += o.tp;
    fp += o.fp;
    fn += o.fn;
    tn += o.tn;
  }
  int64_t total() const { return tp + fp + fn + tn; }
};

struct ClassificationMetrics {
  double accuracy = 0.0;   // (tp + tn) / total, 0 for no samples
  double precision = 0.0;  // tp / (tp + fp), 0 when nothing is predicted positive
  double recall = 0.0;     // tp / (tp + fn), 0 when there are no positives
  double f1 = 0.0;         // 2 p r / (p + r), 0 when p + r = 0
  Confusion confusion;
};

ClassificationMetrics MetricsOf(const Confusion& confusion);

}  // namespace dog::eval

#endif  // DOG_CORE_EVAL_CLASSIFICATION_H_
