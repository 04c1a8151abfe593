// Ground truth of a frame (dog.v1.GroundTruth) as core planes: CellClass per cell and the heading
// of dynamic cells in radians, checked against the frame's grid shape; and its listed objects in
// the grid's cell coordinates.
#ifndef DOG_CLIENT_DOGCTL_TRUTH_PLANES_H_
#define DOG_CLIENT_DOGCTL_TRUTH_PLANES_H_

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/eval/heading.h"
#include "core/grid/grid.h"
#include "dog/v1/ground_truth.pb.h"

namespace dog::dogctl {

struct TruthPlanes {
  std::vector<uint8_t> labels;  // rows * cols CellClass values (0, 1, 2)
  std::vector<float> heading;   // rows * cols radians; 0 where no heading is given
};

// DATA_LOSS naming the field when cell_class does not have rows * cols bytes or holds a value
// above 2, or when the heading plane (optional: absent means all 0) does not decode to
// rows * cols values.
absl::StatusOr<TruthPlanes> TruthFromProto(const v1::GroundTruth& truth, int rows, int cols);

// The objects of `truth`: pose centre in cell coordinates of `geometry`, speed |velocity| and
// the moving flag. Objects outside the grid are kept (their centre is what is compared).
std::vector<eval::TruthObject> TruthObjectsFromProto(const v1::GroundTruth& truth,
                                                     const GridGeometry& geometry);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_TRUTH_PLANES_H_
