// Programmatic DOG scenes with chosen per-cell statistics, for unit, integration and end-to-end
// tests (baseline, clustering, server, client). Not for production code.
//
// A GridBuilder owns one dog::Grid and paints axis-aligned boxes of cells with a statistic
// profile. Later boxes overwrite earlier ones; boxes are clipped to the grid (a box partly or
// wholly outside the grid paints only the cells inside). Alongside the planes it records the
// intended per-cell class (labels()) and the boxes painted (boxes()), so tests can compare a
// classifier or clusterer against what the scene was built to contain.
//
// Profiles (defaults chosen so that the Nuss baseline with its default thresholds — BetP(O) >= 0.7
// and Mahalanobis distance >= 3 — classifies every painted cell as labelled):
//   Free     m(F) high, m(O) 0, no velocity, zero variance (no particles)   -> kFreeOrUnknown
//   Unknown  m(O) = m(F) = 0 (BetP 0.5), no velocity, zero variance          -> kFreeOrUnknown
//   Moving   m(O) high, converged velocity, small variance (large distance)  -> kDynamic
//   Static   m(O) high, near-zero velocity, small variance (small distance)  -> kStatic
//   Clutter  m(O) high, large velocity AND large variance (small distance)   -> kStatic
//
// Every method keeps the masses valid (m(O), m(F) in [0, 1], m(O) + m(F) <= 1) and variances
// >= 0; arguments that would break this abort the test with a message (a programming error in
// the test, not a runtime condition). Deterministic: the same calls give bit-identical grids on
// every platform (the noise generator is std::mt19937_64 mapped by hand, no std distributions).
// Not thread-safe; a builder is used by one test at a time. Build() may be called repeatedly.
#ifndef DOG_TESTS_UTIL_GRID_BUILDER_H_
#define DOG_TESTS_UTIL_GRID_BUILDER_H_

#include <cstdint>
#include <string>
#include <vector>

#include "core/grid/grid.h"

namespace dog::testing {

// Default statistics of the profiles (masses unitless, velocities m/s, variances (m/s)^2).
inline constexpr float kObjectOccMass = 0.95f;    // moving and static boxes
inline constexpr float kClutterOccMass = 0.85f;   // clutter patches
inline constexpr float kFreeMass = 0.9f;          // free background
inline constexpr float kMovingVariance = 0.1f;    // converged particle velocities
inline constexpr float kStaticVariance = 0.1f;    // static objects: converged at ~0
inline constexpr float kStaticSpeed = 0.05f;      // residual |v| of static objects
inline constexpr float kClutterVariance = 25.0f;  // particles disagree wildly

// The values of one cell, in channel order.
struct CellValues {
  float occ_mass = 0.0f;
  float free_mass = 0.0f;
  float vel_x = 0.0f;
  float vel_y = 0.0f;
  float var_vx = 0.0f;
  float var_vy = 0.0f;
  float cov_vxy = 0.0f;
};

// One painted box: cells [row0, row0 + rows) x [col0, col0 + cols) before clipping.
struct BoxSpec {
  int row0 = 0;
  int col0 = 0;
  int rows = 0;
  int cols = 0;
  CellLabel label = CellLabel::kFreeOrUnknown;
  bool clutter = false;  // true for AddClutter boxes (label kStatic)
  CellValues values;     // the profile painted (before noise)
};

// Deterministic noise applied by Build() to every cell: masses jitter uniformly by
// +-mass_jitter (then are clamped valid), velocities by +-velocity_jitter m/s on occupied cells
// (BetP(O) >= 0.7 before noise), variances are scaled by a factor in [1 - variance_jitter,
// 1 + variance_jitter]. With the defaults no cell changes its intended class unless its profile
// sits close to a baseline threshold (BetP(O) within 0.03 of 0.7, or distance within ~20 % of 3).
struct NoiseSpec {
  uint64_t seed = 1;
  float mass_jitter = 0.02f;
  float velocity_jitter = 0.05f;
  float variance_jitter = 0.1f;
};

class GridBuilder {
 public:
  // Aborts when rows/cols/cell_size_m are rejected by dog::Grid::Create. Starts all-unknown.
  GridBuilder(int rows, int cols, float cell_size_m = 0.15f);

  // Frame metadata copied into the built grid.
  GridBuilder& Origin(double origin_x_m, double origin_y_m);
  GridBuilder& Frame(int64_t timestamp_us, uint64_t frame_index, std::string source_id = "test");
  GridBuilder& Ego(double x_m, double y_m, double yaw_rad);

  // Paints the whole grid as free space with m(F) = free_mass (m(O) = 0).
  GridBuilder& Free(float free_mass = kFreeMass);

  // A converged moving object: m(O) = occ_mass, m(F) = 0, mean velocity (vx, vy) m/s (world
  // frame), var_vx = var_vy = var, cov = 0. Labelled kDynamic; aborts unless the resulting
  // Mahalanobis distance is >= 3 and BetP(O) >= 0.7 (so the label is true to the statistics).
  GridBuilder& AddMovingBox(int row0, int col0, int h, int w, float vx, float vy,
                            float var = kMovingVariance, float occ_mass = kObjectOccMass);

  // A static object: m(O) = occ_mass, m(F) = 0, velocity (kStaticSpeed, 0), variance
  // kStaticVariance in x and y (distance ~0.16). Labelled kStatic.
  GridBuilder& AddStaticBox(int row0, int col0, int h, int w, float occ_mass = kObjectOccMass);

  // Clutter: occupied, large mean velocity (vx, vy) but even larger variance var, so the
  // Mahalanobis distance stays small. Labelled kStatic; aborts unless the distance is < 3.
  GridBuilder& AddClutter(int row0, int col0, int h, int w, float vx, float vy,
                          float var = kClutterVariance, float occ_mass = kClutterOccMass);

  // Unobserved cells: m(O) = m(F) = 0, no velocity. Labelled kFreeOrUnknown.
  GridBuilder& AddUnknown(int row0, int col0, int h, int w);

  // Paints an arbitrary profile with an explicit label (for edge cases such as correlated
  // covariances). Aborts if the values are not valid DOG values.
  GridBuilder& AddBox(int row0, int col0, int h, int w, const CellValues& values, CellLabel label);

  // Enables deterministic noise in Build() (see NoiseSpec).
  GridBuilder& Noise(const NoiseSpec& noise);
  GridBuilder& Noise(uint64_t seed) { return Noise(NoiseSpec{.seed = seed}); }

  // The grid with every painted box and, if enabled, the noise. Always passes dog::ValidateGrid.
  Grid Build() const;

  // Intended per-cell class, row-major, one CellLabel (as uint8_t) per cell.
  const std::vector<uint8_t>& labels() const { return labels_; }
  // The boxes painted, in call order (Free() is not a box).
  const std::vector<BoxSpec>& boxes() const { return boxes_; }
  // Only the AddMovingBox boxes, in call order (the "objects" of the scene).
  std::vector<BoxSpec> moving_boxes() const;

  int rows() const { return grid_.rows(); }
  int cols() const { return grid_.cols(); }

 private:
  void Paint(const BoxSpec& box);
  static void ApplyNoise(const NoiseSpec& noise, Grid& grid);

  Grid grid_;
  std::vector<uint8_t> labels_;
  std::vector<BoxSpec> boxes_;
  bool noise_enabled_ = false;
  NoiseSpec noise_;
};

// A demo scene scaled to rows x cols (object sizes and positions are fractions of the grid, at
// least one cell): free background, an unobserved band along the top, a static wall along the
// left edge and a parked (static) car, three moving vehicles (+x at ~8 m/s, -x at ~6 m/s, +y at
// ~5 m/s), two clutter patches, and mild noise. `seed` jitters positions (by at most 2 % of the
// grid) and speeds (by at most 10 %) and seeds the noise. For rows, cols >= 32 no two boxes
// overlap. Aborts for dims dog::Grid::Create rejects.
GridBuilder MakeDemoScene(int rows, int cols, uint64_t seed);
Grid MakeDemoGrid(int rows, int cols, uint64_t seed);

}  // namespace dog::testing

#endif  // DOG_TESTS_UTIL_GRID_BUILDER_H_
