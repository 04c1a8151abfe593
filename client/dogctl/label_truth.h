// Ground-truth records (dog.v1.GroundTruth) from labels: from annotation polygons (dogctl label
// import) and from automatic per-cell labels (dogctl label --auto).
//
// Polygons -> cells: a cell is dynamic when its centre lies strictly inside a polygon labelled
// "dynamic" (annotation_geometry.h) and, unless all_cells_in_polygon, the DOG marks it occupied
// (BetP(O) >= occupancy_threshold: only occupied cells are evaluated, thesis §5.1). Every other
// occupied cell is static, the rest free/unknown. A dynamic cell's heading is the heading of the
// last polygon (in file order) that contains it; polygons without a heading give 0. One object
// per dynamic polygon: footprint = the polygon in world metres (counter-clockwise), pose = mean of
// its dynamic cells' centres with yaw = its heading, velocity = mean DOG velocity of those cells.
#ifndef DOG_CLIENT_DOGCTL_LABEL_TRUTH_H_
#define DOG_CLIENT_DOGCTL_LABEL_TRUTH_H_

#include <cstdint>
#include <span>
#include <vector>

#include "client/dogctl/annotation_model.h"
#include "core/grid/grid.h"
#include "core/objects/objects.h"
#include "dog/v1/ground_truth.pb.h"

namespace dog::dogctl {

struct TruthOptions {
  float occupancy_threshold = kDefaultOccupancyThreshold;
  bool all_cells_in_polygon = false;
};

v1::GroundTruth TruthFromRegions(const Grid& grid, uint64_t frame_index,
                                 std::span<const Region> regions, const TruthOptions& options);

// From per-cell labels (CellClass bytes, grid.cell_count()) and the objects of their clusters
// (`cluster_ids` per cell; object k has id k): dynamic cells take the heading of their object
// (heading_cnn_rad when set, else heading_velocity_rad); footprints are the objects' outer-corner
// polygons. Objects whose cells were suppressed (no dynamic cell left) are left out.
v1::GroundTruth TruthFromLabels(const Grid& grid, uint64_t frame_index,
                                std::span<const uint8_t> labels,
                                std::span<const uint32_t> cluster_ids,
                                std::span<const DynamicObject> objects);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_LABEL_TRUTH_H_
