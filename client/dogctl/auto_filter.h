// False-positive suppression of automatically labelled frames (thesis §3.3, §5.3): the dynamic
// cells are clustered, and a cluster is kept only when
//   * it has at least min_cluster_cells cells,
//   * its mean normalised velocity |(vx / sqrt(var_vx), vy / sqrt(var_vy))| (thesis eq. 3.2,
//     averaged over the cluster's cells) is at least min_normalized_velocity, and
//   * p = m * v (thesis eq. 3.10: m the cluster's mean Mahalanobis distance, v the speed of its
//     mean velocity in m/s) is at least min_p.
// Thresholds of 0 disable their test. Suppressed clusters' cells become static (they are
// occupied, the classifier just had no reason to call them moving). Stateless, thread-safe.
#ifndef DOG_CLIENT_DOGCTL_AUTO_FILTER_H_
#define DOG_CLIENT_DOGCTL_AUTO_FILTER_H_

#include <cstdint>
#include <span>
#include <vector>

#include "core/grid/grid.h"

namespace dog::dogctl {

struct AutoFilter {
  double min_normalized_velocity = 0.0;
  double min_p = 0.0;
  int min_cluster_cells = 0;
};

struct ClusterStats {
  uint32_t id = 0;
  int cells = 0;
  double mean_normalized_velocity = 0.0;
  double mean_mahalanobis = 0.0;
  double speed_mps = 0.0;  // |mean velocity|
  double p = 0.0;          // mean_mahalanobis * speed_mps
  bool kept = true;
};

// Statistics of clusters 1..K of `cluster_ids` (one id per cell of `grid`, 0 = none), in id
// order, with `kept` decided by `filter`. Precondition (aborts): cluster_ids has
// grid.cell_count() entries.
std::vector<ClusterStats> ClusterStatistics(const Grid& grid, std::span<const uint32_t> cluster_ids,
                                            const AutoFilter& filter);

// Sets the cells of clusters that were not kept to CellLabel::kStatic in `labels`.
void SuppressClusters(std::span<const ClusterStats> stats, std::span<const uint32_t> cluster_ids,
                      std::span<uint8_t> labels);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_AUTO_FILTER_H_
