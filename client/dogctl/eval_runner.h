// The evaluation loop of dogctl eval: every frame of every recording is sent to the server once
// per method (the Nuss baseline and any served model), and the answers are scored against the
// frame's ground truth with core/eval on the cells the DOG marks occupied (thesis §5.1).
//   * Baseline ("nuss_baseline"): labels from the Baseline RPC; the ROC score of a cell is its
//     Mahalanobis distance (computed here with core/grid, the quantity the baseline thresholds),
//     as training/dogtrain/evaluate.py does.
//   * A CNN model: Orient when it has orientation heads (per-cell heading plane requested), else
//     Segment; the ROC score is the dynamic-probability plane, the labels are the model's decision
//     at its threshold (or --decision-threshold).
// The group of a frame is its recording's scenario family (header), "unknown" when empty.
#ifndef DOG_CLIENT_DOGCTL_EVAL_RUNNER_H_
#define DOG_CLIENT_DOGCTL_EVAL_RUNNER_H_

#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "client/dog_client.h"
#include "client/dogctl/progress.h"
#include "core/eval/evaluation.h"

namespace dog::dogctl {

inline constexpr char kBaselineMethod[] = "nuss_baseline";

struct EvalMethod {
  std::string name;  // kBaselineMethod or a served model's name
  bool baseline = false;
  bool orientation = false;  // the model has orientation heads (Orient)
  std::string version;       // filled from the answers
  float threshold = 0.0f;    // decision (CNN) or Mahalanobis (baseline) threshold applied
};

struct EvalRunSettings {
  std::vector<std::string> recordings;
  std::vector<EvalMethod> methods;
  float occupancy_threshold = kDefaultOccupancyThreshold;
  std::optional<float> decision_threshold;     // CNN; unset: each model's own
  std::optional<float> mahalanobis_threshold;  // baseline; unset: the server's
  uint64_t every = 1;
};

// Fills `evaluation` (whose settings must carry the same occupancy threshold) and the methods'
// versions and thresholds. FAILED_PRECONDITION naming the frame when a frame has no ground
// truth; a failing call ends the run with its status, naming the frame and method.
absl::Status RunEvaluation(const client::DogClient& client, EvalRunSettings& settings,
                           eval::Evaluation& evaluation, ProgressReporter& progress);

// Resolves the --models list against the server: "baseline"/"nuss_baseline" is the baseline,
// any other name must be a loaded model (GetModelInfo) serving segmentation.
absl::StatusOr<std::vector<EvalMethod>> ResolveMethods(const client::DogClient& client,
                                                       const std::vector<std::string>& names);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_EVAL_RUNNER_H_
