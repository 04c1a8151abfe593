// Pictures of simulator frames (OpenCV, BGR 8-bit). Cell (r, c) is pixel (c, r): north up.
//  - RenderDog: grey = occupancy (darker = higher BetP(O)); occupied cells moving faster than
//    0.5 m/s are coloured by velocity direction (hue) and speed (saturation, full at 8 m/s).
//  - RenderLabels: white free/unknown, grey static, dynamic coloured by heading (or red without).
//  - RenderPanel: crop of the centre `crop` cells of DOG | baseline | ground truth side by side.
#ifndef DOG_SIM_DOGSIM_RENDER_H_
#define DOG_SIM_DOGSIM_RENDER_H_

#include <cstdint>
#include <opencv2/core.hpp>
#include <span>
#include <string>

#include "absl/status/status.h"
#include "core/grid/grid.h"
#include "sim/truth/ground_truth.h"

namespace dog::sim {

cv::Mat RenderDog(const Grid& grid);
cv::Mat RenderLabels(int rows, int cols, std::span<const uint8_t> labels,
                     std::span<const float> heading);
cv::Mat RenderPanel(const Grid& grid, std::span<const uint8_t> baseline,
                    const GroundTruthFrame& truth, int crop);
absl::Status WritePng(const std::string& path, const cv::Mat& image);

}  // namespace dog::sim

#endif  // DOG_SIM_DOGSIM_RENDER_H_
