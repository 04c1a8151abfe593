#include "sim/sensor/inverse_sensor_model.h"

#include <algorithm>
#include <cmath>

namespace dog::sim {
namespace {

// atan2 with |error| < 1e-5 rad (an 11th-order odd polynomial for atan on [0, 1]), far below
// the 0.25-degree (4.4e-3 rad) beam spacing, and several times faster than std::atan2.
inline double FastAtan2(double y, double x) {
  const double ax = std::abs(x), ay = std::abs(y);
  const double mx = std::max(ax, ay), mn = std::min(ax, ay);
  if (mx == 0.0) return 0.0;
  const double a = mn / mx, s = a * a;
  double r = a * (0.99997726 +
                  s * (-0.33262347 +
                       s * (0.19354346 + s * (-0.11643287 + s * (0.05265332 + s * -0.01172120)))));
  if (ay > ax) r = 1.57079632679489662 - r;
  if (x < 0.0) r = 3.14159265358979324 - r;
  return y < 0.0 ? -r : r;
}

}  // namespace

MeasurementGrid BuildMeasurementGrid(const LidarScan& scan, const GridGeometry& geometry,
                                     const InverseSensorParams& params, ThreadPool* pool) {
  MeasurementGrid m;
  m.geometry = geometry;
  const size_t cells = geometry.cell_count();
  m.occ.assign(cells, 0.0f);
  m.free.assign(cells, 0.0f);
  const int beams = static_cast<int>(scan.range_m.size());
  if (beams == 0) return m;
  const double inv_step = 1.0 / scan.angle_step_rad;
  const double sigma = params.hit_sigma_m;
  const double inv_2s2 = 1.0 / (2.0 * sigma * sigma);
  const double band = 3.0 * sigma;
  const double max_r2 = double(params.max_range_m) * params.max_range_m;
  const double min_r2 = double(params.min_range_m) * params.min_range_m;
  auto rows = [&](int /*task*/, int64_t r0, int64_t r1) {
    for (int64_t r = r0; r < r1; ++r) {
      const double dy = geometry.CellCenterY(static_cast<double>(r)) - scan.origin.y();
      for (int c = 0; c < geometry.cols; ++c) {
        const double dx = geometry.CellCenterX(c) - scan.origin.x();
        const double r2 = dx * dx + dy * dy;
        if (r2 > max_r2 || r2 < min_r2) continue;
        const double range = std::sqrt(r2);
        const double phi = FastAtan2(dy, dx);
        int b = static_cast<int>(std::lround((phi - scan.angle0_rad) * inv_step)) % beams;
        if (b < 0) b += beams;
        const float z = scan.range_m[b];
        const size_t i = static_cast<size_t>(r) * geometry.cols + c;
        if (z < 0.0f) {
          if (range <= params.no_return_free_range_m) m.free[i] = params.p_free_no_return;
          continue;
        }
        const double d = range - z;
        if (d > band) continue;  // behind the return: unknown
        const double g = d >= -band ? std::exp(-d * d * inv_2s2) : 0.0;
        m.occ[i] = static_cast<float>(params.p_occ * g);
        m.free[i] = d < 0.0 ? static_cast<float>(params.p_free * (1.0 - g)) : 0.0f;
      }
    }
  };
  if (pool != nullptr) {
    pool->ParallelFor(geometry.rows, 4 * pool->threads(), rows);
  } else {
    rows(0, 0, geometry.rows);
  }
  // Splat every return into the cell holding its end point.
  for (int b = 0; b < beams; ++b) {
    const float z = scan.range_m[b];
    if (z < 0.0f) continue;
    const double a = scan.angle0_rad + b * scan.angle_step_rad;
    const double x = scan.origin.x() + z * std::cos(a);
    const double y = scan.origin.y() + z * std::sin(a);
    const double col = std::floor((x - geometry.origin_x_m) / geometry.cell_size_m);
    const double row = std::floor((geometry.origin_y_m - y) / geometry.cell_size_m);
    if (col < 0 || row < 0 || col >= geometry.cols || row >= geometry.rows) continue;
    const size_t i = static_cast<size_t>(row) * geometry.cols + static_cast<size_t>(col);
    m.occ[i] = std::max(m.occ[i], params.p_occ);
    m.free[i] = std::min(m.free[i], 1.0f - m.occ[i]);
  }
  return m;
}

}  // namespace dog::sim
