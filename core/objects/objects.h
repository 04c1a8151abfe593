// Dynamic objects from per-cell labels: DBSCAN clusters of dynamic cells (thesis §4.1.2, eps and
// minPts in cells), convex hull in world metres, centroid, cell count, mean velocity and heading
// from the mean velocity (thesis eq. 3.9). Stateless and thread-safe.
#ifndef DOG_CORE_OBJECTS_OBJECTS_H_
#define DOG_CORE_OBJECTS_OBJECTS_H_

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/grid/grid.h"

namespace dog {

// Largest accepted eps_cells: bounds the neighbourhood (~pi * eps^2 offsets per cell, 81 at the
// limit) so that a request cannot make clustering arbitrarily expensive (DESIGN §7): DBSCAN is
// O(dynamic cells * offsets), about 0.1 s for a 600 x 600 grid of only dynamic cells at the limit.
inline constexpr float kMaxClusterEpsCells = 5.0f;

struct ClusterParams {
  float eps_cells = 2.0f;  // neighbourhood radius (Euclidean, in cells), (0, kMaxClusterEpsCells]
  int min_pts = 3;         // cells within eps (itself included) for a core cell, >= 1
};

struct Point2 {
  double x = 0.0;
  double y = 0.0;
};

struct DynamicObject {
  uint32_t id = 0;                        // 1-based, ordered by first cell in row-major order
  std::vector<int> cells;                 // row-major cell indices of the cluster, ascending
  std::vector<Point2> hull;               // convex hull of cell centres, world metres, CCW
  Point2 centroid;                        // mean of cell centres, world metres
  double mean_vx = 0.0, mean_vy = 0.0;    // mean DOG velocity, m/s
  double heading_velocity_rad = 0.0;      // atan2(mean_vy, mean_vx)
  std::optional<double> heading_cnn_rad;  // filled by callers that have CNN heads
  float score = 0.0f;
};

// INVALID_ARGUMENT naming the parameter.
absl::Status CheckClusterParams(const ClusterParams& params);

// Cluster ids per cell (0 = noise / not dynamic, k = object k). DBSCAN over cells whose label is
// CellLabel::kDynamic; a cell within eps of cells of two clusters joins the one whose first core
// cell comes first in row-major order. Where DBSCAN provably equals connected components —
// min_pts <= 2 and eps_cells in [1, 2): 4-connectivity for eps < sqrt(2), 8-connectivity for
// eps >= sqrt(2), components of one cell dropped as noise when min_pts == 2 (details in
// core/objects/clustering.h) — a connected-components fast path is taken. INVALID_ARGUMENT for
// bad params, geometry outside 1..kMaxGridDim, or labels.size() != rows * cols.
absl::StatusOr<std::vector<uint32_t>> ClusterDynamicCells(const GridGeometry& geometry,
                                                          std::span<const uint8_t> labels,
                                                          const ClusterParams& params);

// The clusters of a frame's dynamic cells in sparse form: cells[k] is the k-th dynamic cell in
// row-major order (ascending) and ids[k] its cluster id, 0 = noise, numbered as
// ClusterDynamicCells numbers them.
struct DynamicCellClusters {
  std::vector<int> cells;
  std::vector<uint32_t> ids;  // ids.size() == cells.size()
};

// ClusterDynamicCells without the plane of rows * cols ids: the same ids, at the dynamic cells
// only. Past the one pass over `labels` that finds the dynamic cells, its cost grows with their
// number, not with the grid's. Same errors as ClusterDynamicCells.
absl::StatusOr<DynamicCellClusters> ClusterDynamicCellsSparse(const GridGeometry& geometry,
                                                              std::span<const uint8_t> labels,
                                                              const ClusterParams& params);

// Objects from a cluster-id plane: hull, centroid, count, mean velocity, velocity heading.
// `grid` supplies geometry and the velocities of the object cells (read cell by cell, so planes
// pending decode stay pending). One object per distinct non-zero id, sorted by id
// (which keeps the ids given); hull as core/objects/hull.h (1 vertex for one cell, 2 for cells on
// a line); score 0 and heading_cnn_rad empty (callers fill them). Precondition (aborts):
// cluster_ids.size() == grid.cell_count().
std::vector<DynamicObject> ExtractObjects(const Grid& grid, std::span<const uint32_t> cluster_ids);
// The same objects from the sparse form (ClusterDynamicCellsSparse), visiting only its cells.
// Preconditions (abort): ids.size() == cells.size(), cells ascending and each < cell_count().
std::vector<DynamicObject> ExtractObjects(const Grid& grid, const DynamicCellClusters& clusters);

// Mean heading of a cluster from per-cell sin/cos planes: atan2(mean sin, mean cos) (thesis
// §3.2.1). Returns nullopt for an empty cluster or when both means are 0. Preconditions (abort):
// the planes have equal size and every cell indexes into them.
std::optional<double> MeanHeading(std::span<const int> cells, std::span<const float> sin_plane,
                                  std::span<const float> cos_plane);

}  // namespace dog

#endif  // DOG_CORE_OBJECTS_OBJECTS_H_
