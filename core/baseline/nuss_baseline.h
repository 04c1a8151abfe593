// The classical per-cell dynamic/static decision of Nuss et al. (thesis §4.1.2): a cell is
// dynamic when it is occupied (BetP(O) >= occupancy_threshold) and the Mahalanobis distance of
// its mean velocity from zero is >= mahalanobis_threshold; occupied otherwise -> static; not
// occupied -> free/unknown. Stateless and thread-safe.
#ifndef DOG_CORE_BASELINE_NUSS_BASELINE_H_
#define DOG_CORE_BASELINE_NUSS_BASELINE_H_

#include <cstdint>
#include <span>
#include <vector>

#include "absl/status/status.h"
#include "core/grid/grid.h"

namespace dog {

struct BaselineParams {
  float occupancy_threshold = kDefaultOccupancyThreshold;  // BetP(O), [0, 1]
  float mahalanobis_threshold = 3.0f;  // distance m (not m^2), >= 0; 3 sigma (thesis §4.1.2)
};

// INVALID_ARGUMENT naming the parameter when a threshold is out of range or not finite.
absl::Status CheckBaselineParams(const BaselineParams& params);

// Writes one CellLabel per cell into `labels` (grid.cell_count() bytes). Optional `distance`
// (same size or empty) receives the Mahalanobis distance m per cell.
absl::Status ClassifyBaseline(const Grid& grid, const BaselineParams& params,
                              std::span<uint8_t> labels, std::span<float> distance = {});

}  // namespace dog

#endif  // DOG_CORE_BASELINE_NUSS_BASELINE_H_
