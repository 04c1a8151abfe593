// Inverse sensor model: one lidar scan -> measurement grid of Dempster-Shafer masses
// (m(O), m(F)) on the DOG's grid (thesis Figure 2.7): high occupied mass around each return,
// free mass between the sensor and the return, nothing (unknown, m(O) = m(F) = 0) behind it and
// outside the sensor range.
//
// Evaluated per cell: the cell centre's polar coordinates (r, phi) about the sensor select the
// nearest beam; with d = r - z (z the beam's range):
//   m(O) = p_occ * g(d),  g(d) = exp(-d^2 / (2 sigma^2)) for |d| <= 3 sigma, else 0;
//   m(F) = p_free * (1 - g(d)) for d < 0, else 0.
// Beams without a return give m(F) = p_free_no_return up to no_return_free_range_m (default 0:
// unknown, since a missing return says nothing certain). Every return also marks the cell that
// contains its end point with m(O) = p_occ, so thin objects between beam-cell centres are not
// lost. Masses always satisfy 0 <= m(O), m(F) and m(O) + m(F) <= 1.
#ifndef DOG_SIM_SENSOR_INVERSE_SENSOR_MODEL_H_
#define DOG_SIM_SENSOR_INVERSE_SENSOR_MODEL_H_

#include <vector>

#include "core/grid/grid.h"
#include "sim/common/thread_pool.h"
#include "sim/sensor/lidar.h"

namespace dog::sim {

struct InverseSensorParams {
  float p_occ = 0.85f;
  float p_free = 0.55f;
  float hit_sigma_m = 0.12f;
  float no_return_free_range_m = 0.0f;
  float p_free_no_return = 0.2f;
  float max_range_m = 50.0f;  // cells beyond stay unknown
  float min_range_m = 1.0f;   // cells closer (the ego's own body) stay unknown
};

// Measurement masses on a grid geometry (same row-major layout as dog::Grid).
struct MeasurementGrid {
  GridGeometry geometry;
  std::vector<float> occ;   // m(O | z)
  std::vector<float> free;  // m(F | z)
};

// Builds the measurement grid for `scan` on `geometry`. Uses `pool` for rows (may be null).
MeasurementGrid BuildMeasurementGrid(const LidarScan& scan, const GridGeometry& geometry,
                                     const InverseSensorParams& params, ThreadPool* pool);

}  // namespace dog::sim

#endif  // DOG_SIM_SENSOR_INVERSE_SENSOR_MODEL_H_
