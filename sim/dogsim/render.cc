#include "sim/dogsim/render.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <string_view>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/grid/derived.h"
#include "core/io/atomic_file.h"
#include "core/io/png_writer.h"

namespace dog::sim {
namespace {

// HSV (hue from an angle, saturation and value in [0, 1]) to BGR.
cv::Vec3b Hsv(double angle_rad, double sat, double val) {
  double h = angle_rad / (2.0 * std::numbers::pi);
  h = (h - std::floor(h)) * 6.0;
  sat = std::clamp(sat, 0.0, 1.0);
  val = std::clamp(val, 0.0, 1.0);
  const int sector = static_cast<int>(h) % 6;
  const double f = h - std::floor(h);
  const double p = val * (1 - sat), q = val * (1 - sat * f), t = val * (1 - sat * (1 - f));
  double r, g, b;
  switch (sector) {
    case 0:
      r = val;
      g = t;
      b = p;
      break;
    case 1:
      r = q;
      g = val;
      b = p;
      break;
    case 2:
      r = p;
      g = val;
      b = t;
      break;
    case 3:
      r = p;
      g = q;
      b = val;
      break;
    case 4:
      r = t;
      g = p;
      b = val;
      break;
    default:
      r = val;
      g = p;
      b = q;
      break;
  }
  auto u8 = [](double v) { return static_cast<uint8_t>(std::lround(255.0 * v)); };
  return cv::Vec3b(u8(b), u8(g), u8(r));
}

}  // namespace

cv::Mat RenderDog(const Grid& grid) {
  cv::Mat img(grid.rows(), grid.cols(), CV_8UC3);
  const auto occ = grid.plane(Channel::kOccMass);
  const auto fr = grid.plane(Channel::kFreeMass);
  const auto vx = grid.plane(Channel::kVelX);
  const auto vy = grid.plane(Channel::kVelY);
  for (int r = 0; r < grid.rows(); ++r) {
    for (int c = 0; c < grid.cols(); ++c) {
      const size_t i = static_cast<size_t>(r) * grid.cols() + c;
      const float p = PignisticOccupancy(occ[i], fr[i]);
      const double speed = std::hypot(vx[i], vy[i]);
      if (p >= kDefaultOccupancyThreshold && speed >= 0.5) {
        img.at<cv::Vec3b>(r, c) = Hsv(std::atan2(vy[i], vx[i]), speed / 8.0, 1.0 - 0.3 * p);
      } else {
        const uint8_t g = static_cast<uint8_t>(std::lround(255.0 * (1.0 - p)));
        img.at<cv::Vec3b>(r, c) = cv::Vec3b(g, g, g);
      }
    }
  }
  return img;
}

cv::Mat RenderLabels(int rows, int cols, std::span<const uint8_t> labels,
                     std::span<const float> heading) {
  cv::Mat img(rows, cols, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const size_t i = static_cast<size_t>(r) * cols + c;
      if (labels[i] == static_cast<uint8_t>(CellLabel::kStatic)) {
        img.at<cv::Vec3b>(r, c) = cv::Vec3b(90, 90, 90);
      } else if (labels[i] == static_cast<uint8_t>(CellLabel::kDynamic)) {
        img.at<cv::Vec3b>(r, c) =
            heading.empty() ? cv::Vec3b(0, 0, 230) : Hsv(heading[i], 1.0, 0.95);
      }
    }
  }
  return img;
}

cv::Mat RenderPanel(const Grid& grid, std::span<const uint8_t> baseline,
                    const GroundTruthFrame& truth, int crop) {
  crop = std::min({crop, grid.rows(), grid.cols()});
  const cv::Rect roi((grid.cols() - crop) / 2, (grid.rows() - crop) / 2, crop, crop);
  std::vector<cv::Mat> parts = {
      RenderDog(grid)(roi), RenderLabels(grid.rows(), grid.cols(), baseline, {})(roi),
      RenderLabels(truth.rows, truth.cols, truth.cell_class, truth.heading)(roi)};
  cv::Mat panel;
  cv::hconcat(parts, panel);
  for (int k = 1; k < 3; ++k) {
    cv::line(panel, cv::Point(k * crop, 0), cv::Point(k * crop, crop - 1), cv::Scalar(0, 0, 0), 2);
  }
  const char* titles[] = {"DOG", "baseline (m>=3)", "ground truth"};
  for (int k = 0; k < 3; ++k) {
    cv::putText(panel, titles[k], cv::Point(k * crop + 6, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  return panel;
}

absl::Status WritePng(const std::string& path, const cv::Mat& image) {
  if (image.depth() != CV_8U) {
    return absl::InvalidArgumentError(absl::StrCat("encoding ", path, ": not an 8-bit image"));
  }
  auto png = io::EncodePng(
      {image.data, image.cols, image.rows, image.channels(), image.step[0], io::ChannelOrder::kBgr},
      /*compression_level=*/9);
  if (!png.ok()) {
    return absl::Status(png.status().code(),
                        absl::StrCat("encoding ", path, ": ", png.status().message()));
  }
  // Through AtomicFile (temp file + rename), so an interrupted run never leaves a truncated PNG
  // under the final name.
  return io::WriteFileAtomic(path, *png);
}

}  // namespace dog::sim
