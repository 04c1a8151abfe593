// Renders a DOG frame as the thesis' picture (Piewak 2016, Figure 2.5): grey level from the
// occupancy, colour from the direction of motion, plus optional label overlays. No protobuf
// here: callers convert wire messages into a core Grid and a RenderOverlay.
//
// Colour coding (the contract tests check):
//   * Every cell starts grey: g = round(255 * (1 - BetP(O))), BetP(O) = m(O) + (1 - m(O) - m(F))/2
//     clamped to [0, 1] — free space is light (m(F) = 1 -> 255), unknown mid grey (128), occupied
//     dark (m(O) = 1 -> 0).
//   * A cell is drawn in colour when it is occupied (BetP(O) >= occupancy_threshold) and its speed
//     |v| >= min_speed_mps. Its HSV colour is: hue = direction of motion atan2(vy, vx) in degrees
//     in [0, 360) (0 = +x red, 90 = +y yellow-green, 180 = -x cyan, 270 = -y violet);
//     with t = clamp((|v| - min_speed) / (full_speed - min_speed), 0, 1):
//     saturation = 0.4 + 0.6 t, value = 0.7 + 0.3 t.
//   * The image is cols*scale wide and rows*scale high; row 0 is the top (world +y up, +x right),
//     each cell a scale x scale block.
//   * Overlays: cells labelled dynamic are outlined in magenta (BGR 255, 0, 255) on the pixels just
//     outside them (the cells keep their coding); object polygons (world metres) are drawn over it
//     as closed red (BGR 0, 0, 255) anti-aliased polylines.
//   * Legend: a colour wheel (hue by angle, saturation 1, value 1, angle measured with +x right
//     and +y up as in the grid) in the top-right corner, when the image is at least 64 px in both
//     directions.
#ifndef DOG_CLIENT_DOGCTL_DOG_RENDER_H_
#define DOG_CLIENT_DOGCTL_DOG_RENDER_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/grid/grid.h"
#include "opencv2/core.hpp"

namespace dog::render {

struct RenderOptions {
  int scale = 2;                                           // pixels per cell, 1..32
  float occupancy_threshold = kDefaultOccupancyThreshold;  // BetP(O) for "occupied"
  float min_speed_mps = 0.5f;                              // slower cells stay grey
  float full_speed_mps = 10.0f;                            // full saturation from here
  bool legend = true;
};

struct WorldPoint {
  double x_m = 0.0;
  double y_m = 0.0;
};

// What to draw over the DOG. `dynamic_cells` is empty or has rows*cols bytes (dog.v1.CellClass
// values; cells == 2 are outlined).
struct RenderOverlay {
  std::vector<uint8_t> dynamic_cells;
  std::vector<std::vector<WorldPoint>> polygons;
};

// The BGR colour of one cell (before scaling and overlays), as specified above.
cv::Vec3b CellColour(float occ_mass, float free_mass, float vel_x, float vel_y,
                     const RenderOptions& options);

// The BGR colour of a moving cell with direction `direction_rad` (CCW from +x) and strength t.
cv::Vec3b MotionColour(double direction_rad, double strength);

// INVALID_ARGUMENT naming the option when scale is outside 1..32, thresholds are not finite,
// min_speed < 0 or full_speed <= min_speed, or the overlay has the wrong size.
absl::StatusOr<cv::Mat> RenderDog(const Grid& grid, const RenderOptions& options,
                                  const RenderOverlay& overlay = {});

// The PNG bytes of an 8-bit gray, BGR or BGRA image (core/io/png_writer.h; no image codec
// library). INVALID_ARGUMENT for another depth or channel count.
absl::StatusOr<std::string> EncodePng(const cv::Mat& image, int compression_level = 6);

// Writes `image` as PNG through io::WriteFileAtomic. Errors name the path.
absl::Status WritePng(const cv::Mat& image, const std::string& path);

}  // namespace dog::render

#endif  // DOG_CLIENT_DOGCTL_DOG_RENDER_H_
