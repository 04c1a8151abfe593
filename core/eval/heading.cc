#include "core/eval/heading.h"

#include <cmath>
#include <limits>
#include <numbers>

#include "absl/strings/str_cat.h"
#include "core/objects/objects.h"

namespace dog::eval {
namespace {

double NearestMovingSpeed(std::span<const TruthObject> objects, double row, double col) {
  double speed = std::numeric_limits<double>::quiet_NaN();
  double best = std::numeric_limits<double>::infinity();
  for (const TruthObject& o : objects) {
    const double d = std::hypot(o.row - row, o.col - col);
    if (o.moving && d < best) {
      best = d;
      speed = o.speed_mps;
    }
  }
  return speed;
}

}  // namespace

double AngleDifference(double a, double b) {
  const double d = a - b;
  return std::abs(std::atan2(std::sin(d), std::cos(d)));
}

HeadingErrorStats HeadingErrors(std::span<const double> predicted, std::span<const double> truth) {
  HeadingErrorStats stats;
  const std::size_t n = std::min(predicted.size(), truth.size());
  if (n == 0) {
    stats.mean_deg = stats.std_deg = std::numeric_limits<double>::quiet_NaN();
    return stats;
  }
  std::vector<double> deg(n);
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    deg[i] = AngleDifference(predicted[i], truth[i]) * 180.0 / std::numbers::pi;
    sum += deg[i];
  }
  stats.count = static_cast<int64_t>(n);
  stats.mean_deg = sum / static_cast<double>(n);
  double sq = 0.0;
  for (double d : deg) sq += (d - stats.mean_deg) * (d - stats.mean_deg);
  stats.std_deg = std::sqrt(sq / static_cast<double>(n));
  return stats;
}

absl::StatusOr<std::vector<ObjectHeading>> ObjectHeadings(
    const Grid& grid, std::span<const uint8_t> truth_labels, std::span<const float> truth_heading,
    std::span<const uint8_t> predicted_dynamic, std::span<const float> cnn_heading,
    std::span<const TruthObject> truth_objects) {
  const std::size_t n = grid.cell_count();
  auto check = [n](std::size_t size, const char* what) -> absl::Status {
    if (size == n) return absl::OkStatus();
    return absl::InvalidArgumentError(
        absl::StrCat(what, ": expected ", n, " cells (rows x cols), got ", size));
  };
  for (absl::Status s :
       {check(truth_labels.size(), "truth_labels"), check(truth_heading.size(), "truth_heading"),
        check(predicted_dynamic.size(), "predicted_dynamic")}) {
    if (!s.ok()) return s;
  }
  if (!cnn_heading.empty()) {
    if (absl::Status s = check(cnn_heading.size(), "cnn_heading"); !s.ok()) return s;
  }
  // 8-connected components: DBSCAN with eps in [sqrt 2, 2) and min_pts 1 (objects.h).
  auto components = ClusterDynamicCells(grid.geometry(), truth_labels,
                                        ClusterParams{.eps_cells = 1.5f, .min_pts = 1});
  if (!components.ok()) return components.status();
  uint32_t count = 0;
  for (uint32_t id : *components) count = std::max(count, id);
  struct Sums {
    double sin_truth = 0, cos_truth = 0, vx = 0, vy = 0, sin_cnn = 0, cos_cnn = 0;
    double row = 0, col = 0;  // sums over all the component's cells, for its centroid
    int cells = 0, all_cells = 0;
  };
  std::vector<Sums> sums(count + 1);
  const auto vx = grid.plane(Channel::kVelX), vy = grid.plane(Channel::kVelY);
  const std::size_t cols = static_cast<std::size_t>(grid.cols());
  for (std::size_t i = 0; i < n; ++i) {
    const uint32_t id = (*components)[i];
    if (id == 0) continue;
    Sums& s = sums[id];
    s.row += static_cast<double>(i / cols);
    s.col += static_cast<double>(i % cols);
    ++s.all_cells;
    if (predicted_dynamic[i] == 0) continue;
    s.sin_truth += std::sin(truth_heading[i]);
    s.cos_truth += std::cos(truth_heading[i]);
    s.vx += vx[i];
    s.vy += vy[i];
    if (!cnn_heading.empty()) {
      s.sin_cnn += std::sin(cnn_heading[i]);
      s.cos_cnn += std::cos(cnn_heading[i]);
    }
    ++s.cells;
  }
  std::vector<ObjectHeading> out;
  for (uint32_t id = 1; id <= count; ++id) {
    const Sums& s = sums[id];
    if (s.cells < kMinObjectCells) continue;
    const double k = s.cells;
    ObjectHeading h;
    h.cells = s.cells;
    h.truth_rad = std::atan2(s.sin_truth / k, s.cos_truth / k);
    h.velocity_rad = std::atan2(s.vy / k, s.vx / k);
    h.speed_mps = std::hypot(s.vx / k, s.vy / k);
    h.truth_speed_mps = NearestMovingSpeed(truth_objects, s.row / s.all_cells, s.col / s.all_cells);
    if (!cnn_heading.empty()) h.cnn_rad = std::atan2(s.sin_cnn / k, s.cos_cnn / k);
    out.push_back(h);
  }
  return out;
}

}  // namespace dog::eval
