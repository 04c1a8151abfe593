// Heading (direction of motion) errors per object, as training/dogtrain/evaluate.py and
// metrics.py compute them (thesis §5.2): ground-truth objects are the 8-connected components of
// ground-truth dynamic cells; each is compared on its cells that the method calls dynamic (at
// least kMinObjectCells of them), with the ground-truth heading as the circular mean of the
// per-cell truth headings, the velocity heading atan2(mean vy, mean vx) of the DOG velocities
// (thesis eq. 3.9), and the CNN heading as the circular mean of the per-cell CNN headings. An
// object's true speed, which decides whether it counts as fast, is that of the moving
// ground-truth object whose footprint centre lies nearest the component's centroid.
// Stateless and thread-safe.
#ifndef DOG_CORE_EVAL_HEADING_H_
#define DOG_CORE_EVAL_HEADING_H_

#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "absl/status/statusor.h"
#include "core/grid/grid.h"

namespace dog::eval {

inline constexpr int kMinObjectCells = 3;

// |a - b| wrapped to [0, pi] (radians).
double AngleDifference(double a, double b);

// Mean and population standard deviation (numpy's default) of |pred - truth| in degrees; NaN
// for both (and count 0) when there are no pairs.
struct HeadingErrorStats {
  double mean_deg = 0.0;
  double std_deg = 0.0;
  int64_t count = 0;
};
HeadingErrorStats HeadingErrors(std::span<const double> predicted, std::span<const double> truth);

// A ground-truth object of a frame as listed in its truth record: footprint centre in cell
// coordinates of the frame's grid (the centre of cell (r, c) at (r, c); GridGeometry::RowAt and
// ColAt), its true speed and whether the recording counts it as moving.
struct TruthObject {
  double row = 0.0;
  double col = 0.0;
  double speed_mps = 0.0;
  bool moving = false;
};

struct ObjectHeading {
  double truth_rad = 0.0;
  double velocity_rad = 0.0;
  double speed_mps = 0.0;  // |mean DOG velocity| over the compared cells
  // Speed of the nearest moving truth object (see above); NaN when the frame lists none.
  double truth_speed_mps = std::numeric_limits<double>::quiet_NaN();
  std::optional<double> cnn_rad;
  int cells = 0;  // compared cells
};

// Per ground-truth object of one frame. `truth_labels` (CellClass bytes), `truth_heading`
// (radians), `predicted_dynamic` (non-zero = the method calls the cell dynamic) have
// grid.cell_count() entries; `cnn_heading` is empty or has as many (radians); `truth_objects`
// are the frame's listed objects (empty: every truth_speed_mps is NaN).
// INVALID_ARGUMENT naming the argument when a size is wrong.
absl::StatusOr<std::vector<ObjectHeading>> ObjectHeadings(
    const Grid& grid, std::span<const uint8_t> truth_labels, std::span<const float> truth_heading,
    std::span<const uint8_t> predicted_dynamic, std::span<const float> cnn_heading = {},
    std::span<const TruthObject> truth_objects = {});

}  // namespace dog::eval

#endif  // DOG_CORE_EVAL_HEADING_H_
