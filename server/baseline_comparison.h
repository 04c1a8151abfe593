// compare_with_baseline (inference.proto BaselineAgreement): the Nuss baseline run on the same
// grid as a CNN, and how far the two agree. Stateless and thread-safe.
//
// Definitions (documented in docs/serving.md):
//   - occupied cells: label != free/unknown. The CNN's refinement and the baseline use the same
//     occupancy threshold (the request's baseline.occupancy_threshold), so both mark the same
//     cells occupied; cells occupied by only one side (a different threshold cannot happen here)
//     would still count, over the union.
//   - dynamic_f1: F1 of the CNN's dynamic cells against the baseline's over occupied cells,
//     2 TP / (2 TP + FP + FN); 1 when neither side has a dynamic cell.
//   - disagreement_ratio: occupied cells whose labels differ / occupied cells; 0 without any.
//   - objects_only_cnn: ids of CNN objects none of whose cells lies in a baseline object;
//     objects_only_baseline: the number of baseline objects none of whose cells lies in a CNN
//     object.
#ifndef DOG_SERVER_BASELINE_COMPARISON_H_
#define DOG_SERVER_BASELINE_COMPARISON_H_

#include <cstdint>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/baseline/nuss_baseline.h"
#include "core/grid/grid.h"
#include "core/objects/objects.h"

namespace dog::server {

struct BaselineAgreement {
  double dynamic_f1 = 1.0;
  double disagreement_ratio = 0.0;
  std::vector<uint32_t> objects_only_cnn;
  uint32_t objects_only_baseline = 0;
  std::vector<uint8_t> baseline_labels;  // one CellLabel per cell
};

// Runs the baseline (labels, DBSCAN objects) on `grid` and compares it with the CNN's refined
// `cnn_labels` and `cnn_objects` (their `cells` filled). INVALID_ARGUMENT for bad parameters or
// a label count that does not match the grid.
absl::StatusOr<BaselineAgreement> CompareWithBaseline(const Grid& grid,
                                                      std::span<const uint8_t> cnn_labels,
                                                      const std::vector<DynamicObject>& cnn_objects,
                                                      const BaselineParams& baseline,
                                                      const ClusterParams& clustering);

// The comparison of two label planes and object lists alone (no baseline run); exposed for tests.
BaselineAgreement CompareLabels(std::span<const uint8_t> cnn_labels,
                                const std::vector<DynamicObject>& cnn_objects,
                                std::span<const uint8_t> baseline_labels,
                                const std::vector<DynamicObject>& baseline_objects);

}  // namespace dog::server

#endif  // DOG_SERVER_BASELINE_COMPARISON_H_
