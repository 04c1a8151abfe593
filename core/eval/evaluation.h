// Accumulates the evaluation of one or more methods (a CNN model, the Nuss baseline) over many
// frames, per group (scenario family), on the cells the DOG itself marks occupied (thesis §5.1:
// BetP(O) >= occupancy_threshold; DESIGN §4). Per (group, method): confusion counts of the
// method's own decision, the scores for the ROC, and per-object heading errors. Not thread-safe.
#ifndef DOG_CORE_EVAL_EVALUATION_H_
#define DOG_CORE_EVAL_EVALUATION_H_

#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "core/eval/classification.h"
#include "core/eval/heading.h"
#include "core/eval/roc.h"
#include "core/grid/grid.h"

namespace dog::eval {

struct EvalSettings {
  float occupancy_threshold = kDefaultOccupancyThreshold;  // BetP(O), [0, 1]
  // Heading errors are also reported for objects whose true speed (ObjectHeading::
  // truth_speed_mps, from FrameTruth::objects) is above this.
  double fast_speed_mps = 2.0;
};

// Ground truth of one frame: CellClass per cell, the heading (radians) of dynamic cells and the
// listed objects (empty: no object counts as fast).
struct FrameTruth {
  std::span<const uint8_t> labels;
  std::span<const float> heading;
  std::span<const TruthObject> objects = {};
};

// One method's answer on one frame, per cell: `scores` (higher = more dynamic; the ROC sweeps a
// threshold over them), `labels` (CellClass bytes: the method's decision at its own threshold),
// optional `cnn_heading` (radians; empty when the method has no orientation heads).
struct MethodOutput {
  std::span<const float> scores;
  std::span<const uint8_t> labels;
  std::span<const float> cnn_heading;
};

struct MethodSummary {
  int64_t frames = 0;
  int64_t occupied_cells = 0;
  int64_t dynamic_cells = 0;  // ground-truth dynamic among the occupied cells
  ClassificationMetrics at_threshold;
  RocCurve roc;
  double auc = 0.0;
  HeadingErrorStats heading_velocity;       // objects with a DOG speed > 0 (as evaluate.py)
  HeadingErrorStats heading_cnn;            // count 0 without CNN headings
  HeadingErrorStats heading_velocity_fast;  // objects truly faster than fast_speed_mps
  HeadingErrorStats heading_cnn_fast;
};

class Evaluation {
 public:
  explicit Evaluation(EvalSettings settings = {}) : settings_(settings) {}

  // INVALID_ARGUMENT naming the argument when a plane does not have grid.cell_count() entries,
  // a score is NaN, or the occupancy threshold is outside [0, 1].
  absl::Status Add(std::string_view group, std::string_view method, const Grid& grid,
                   const FrameTruth& truth, const MethodOutput& output);

  // Groups and methods seen, sorted.
  std::vector<std::string> groups() const;
  std::vector<std::string> methods() const;
  // Summary of `method` over one group, or over every group when `group` is empty.
  MethodSummary Summarize(std::string_view group, std::string_view method) const;
  const EvalSettings& settings() const { return settings_; }

 private:
  struct Accumulator {
    int64_t frames = 0;
    Confusion confusion;
    std::vector<float> scores;
    std::vector<uint8_t> truth;
    std::vector<ObjectHeading> objects;
  };
  EvalSettings settings_;
  std::map<std::pair<std::string, std::string>, Accumulator> acc_;
};

}  // namespace dog::eval

#endif  // DOG_CORE_EVAL_EVALUATION_H_
