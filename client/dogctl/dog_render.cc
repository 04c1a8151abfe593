#include "client/dogctl/dog_render.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string_view>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/grid/derived.h"
#include "core/io/atomic_file.h"
#include "core/io/png_writer.h"
#include "opencv2/imgproc.hpp"

namespace dog::render {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// Hue in degrees [0, 360) for a direction in radians.
float HueDegrees(double direction_rad) {
  double deg = std::fmod(direction_rad * kRadToDeg, 360.0);
  if (deg < 0) deg += 360.0;
  if (deg >= 360.0) deg = 0.0;
  return static_cast<float>(deg);
}

// HSV triple (H degrees, S, V in [0, 1]) of one cell; S = 0 for grey cells.
cv::Vec3f CellHsv(float occ, float free, float vx, float vy, const RenderOptions& options) {
  const float betp = std::clamp(PignisticOccupancy(occ, free), 0.0f, 1.0f);
  const float speed = std::hypot(vx, vy);
  if (betp >= options.occupancy_threshold && speed >= options.min_speed_mps) {
    const float t = std::clamp(
        (speed - options.min_speed_mps) / (options.full_speed_mps - options.min_speed_mps), 0.0f,
        1.0f);
    return {HueDegrees(std::atan2(vy, vx)), 0.4f + 0.6f * t, 0.7f + 0.3f * t};
  }
  const float grey = std::round(255.0f * (1.0f - betp));
  return {0.0f, 0.0f, grey / 255.0f};
}

cv::Mat HsvToBgr8(const cv::Mat& hsv) {
  cv::Mat bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  cv::Mat out;
  bgr.convertTo(out, CV_8UC3, 255.0);
  return out;
}

absl::Status CheckOptions(const RenderOptions& o) {
  if (o.scale < 1 || o.scale > 32) {
    return absl::InvalidArgumentError(absl::StrCat("scale: expected 1..32, got ", o.scale));
  }
  if (!std::isfinite(o.occupancy_threshold) || o.occupancy_threshold < 0 ||
      o.occupancy_threshold > 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("occupancy_threshold: expected [0, 1], got ", o.occupancy_threshold));
  }
  if (!std::isfinite(o.min_speed_mps) || o.min_speed_mps < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("min_speed_mps: expected a finite value >= 0, got ", o.min_speed_mps));
  }
  if (!std::isfinite(o.full_speed_mps) || o.full_speed_mps <= o.min_speed_mps) {
    return absl::InvalidArgumentError(absl::StrCat(
        "full_speed_mps: expected a finite value > min_speed_mps, got ", o.full_speed_mps));
  }
  return absl::OkStatus();
}

// Outlines the cells labelled dynamic: the pixels just outside the scaled mask (3x3 dilation minus
// the mask), so the cells themselves keep their colour coding.
void DrawDynamicOutline(const std::vector<uint8_t>& labels, int rows, int cols, cv::Mat& image) {
  cv::Mat mask(rows, cols, CV_8U);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      mask.at<uint8_t>(r, c) = labels[static_cast<std::size_t>(r) * cols + c] == 2 ? 255 : 0;
    }
  }
  cv::Mat scaled;
  cv::resize(mask, scaled, image.size(), 0, 0, cv::INTER_NEAREST);
  cv::Mat dilated;
  cv::dilate(scaled, dilated, cv::Mat(), cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, 0);
  image.setTo(cv::Scalar(255, 0, 255), dilated - scaled);
}

// Pixel position (fixed point, 4 fractional bits) of a world point.
cv::Point ToPixel(const GridGeometry& g, int scale, const WorldPoint& p) {
  constexpr int kShift = 4;
  const double col = (p.x_m - g.origin_x_m) / g.cell_size_m * scale;
  const double row = (g.origin_y_m - p.y_m) / g.cell_size_m * scale;
  return {static_cast<int>(std::lround(col * (1 << kShift))),
          static_cast<int>(std::lround(row * (1 << kShift)))};
}

void DrawLegend(cv::Mat& image) {
  const int radius = std::min(48, std::min(image.cols, image.rows) / 8);
  const int margin = std::max(2, radius / 4);
  const int cx = image.cols - margin - radius, cy = margin + radius;
  cv::Mat hsv(2 * radius + 1, 2 * radius + 1, CV_32FC3, cv::Scalar(0, 0, 1));
  cv::Mat inside(hsv.size(), CV_8U, cv::Scalar(0));
  for (int dy = -radius; dy <= radius; ++dy) {
    for (int dx = -radius; dx <= radius; ++dx) {
      if (dx * dx + dy * dy > radius * radius) continue;
      // Image rows grow downwards, world y upwards.
      hsv.at<cv::Vec3f>(dy + radius, dx + radius) = {HueDegrees(std::atan2(-dy, dx)), 1.0f, 1.0f};
      inside.at<uint8_t>(dy + radius, dx + radius) = 255;
    }
  }
  const cv::Mat wheel = HsvToBgr8(hsv);
  const cv::Rect roi(cx - radius, cy - radius, 2 * radius + 1, 2 * radius + 1);
  wheel.copyTo(image(roi), inside);
  cv::circle(image, {cx, cy}, radius, cv::Scalar(40, 40, 40), 1, cv::LINE_AA);
}

}  // namespace

cv::Vec3b MotionColour(double direction_rad, double strength) {
  const float t = static_cast<float>(std::clamp(strength, 0.0, 1.0));
  cv::Mat hsv(1, 1, CV_32FC3,
              cv::Scalar(HueDegrees(direction_rad), 0.4f + 0.6f * t, 0.7f + 0.3f * t));
  return HsvToBgr8(hsv).at<cv::Vec3b>(0, 0);
}

cv::Vec3b CellColour(float occ_mass, float free_mass, float vel_x, float vel_y,
                     const RenderOptions& options) {
  cv::Mat hsv(1, 1, CV_32FC3);
  hsv.at<cv::Vec3f>(0, 0) = CellHsv(occ_mass, free_mass, vel_x, vel_y, options);
  return HsvToBgr8(hsv).at<cv::Vec3b>(0, 0);
}

absl::StatusOr<cv::Mat> RenderDog(const Grid& grid, const RenderOptions& options,
                                  const RenderOverlay& overlay) {
  if (absl::Status s = CheckOptions(options); !s.ok()) return s;
  if (!overlay.dynamic_cells.empty() && overlay.dynamic_cells.size() != grid.cell_count()) {
    return absl::InvalidArgumentError(absl::StrCat("overlay.dynamic_cells: expected ",
                                                   grid.cell_count(), " bytes (rows*cols), got ",
                                                   overlay.dynamic_cells.size()));
  }
  const int rows = grid.rows(), cols = grid.cols();
  cv::Mat hsv(rows, cols, CV_32FC3);
  const auto occ = grid.plane(Channel::kOccMass), fre = grid.plane(Channel::kFreeMass);
  const auto vx = grid.plane(Channel::kVelX), vy = grid.plane(Channel::kVelY);
  for (int r = 0; r < rows; ++r) {
    auto* row = hsv.ptr<cv::Vec3f>(r);
    for (int c = 0; c < cols; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * cols + c;
      row[c] = CellHsv(occ[i], fre[i], vx[i], vy[i], options);
    }
  }
  cv::Mat cells = HsvToBgr8(hsv);
  cv::Mat image;
  cv::resize(cells, image, cv::Size(cols * options.scale, rows * options.scale), 0, 0,
             cv::INTER_NEAREST);

  if (!overlay.dynamic_cells.empty()) {
    DrawDynamicOutline(overlay.dynamic_cells, rows, cols, image);
  }
  for (const auto& polygon : overlay.polygons) {
    if (polygon.empty()) continue;
    std::vector<cv::Point> points;
    points.reserve(polygon.size());
    for (const WorldPoint& p : polygon) {
      points.push_back(ToPixel(grid.geometry(), options.scale, p));
    }
    cv::polylines(image, points, /*isClosed=*/true, cv::Scalar(0, 0, 255), 1, cv::LINE_AA,
                  /*shift=*/4);
  }
  if (options.legend && image.cols >= 64 && image.rows >= 64) DrawLegend(image);
  return image;
}

absl::StatusOr<std::string> EncodePng(const cv::Mat& image, int compression_level) {
  if (image.depth() != CV_8U) {
    return absl::InvalidArgumentError(
        absl::StrCat("PNG image: depth is ", image.depth(), "; expected 8-bit (CV_8U)"));
  }
  return io::EncodePng(
      {image.data, image.cols, image.rows, image.channels(), image.step[0], io::ChannelOrder::kBgr},
      compression_level);
}

absl::Status WritePng(const cv::Mat& image, const std::string& path) {
  // Encoded in memory and written through AtomicFile (temp file, fsync, rename): cv::imwrite
  // wrote the final path directly, so a full disk or a killed dogctl left a truncated PNG that
  // looked like a finished render (found by tests/reliability/faults_e2e.py).
  auto png = EncodePng(image);
  if (!png.ok()) {
    return absl::Status(png.status().code(), absl::StrCat("cannot encode PNG for '", path,
                                                          "': ", png.status().message()));
  }
  return io::WriteFileAtomic(path, *png);
}

}  // namespace dog::render
