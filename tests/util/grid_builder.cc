#include "tests/util/grid_builder.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <utility>

#include "absl/status/statusor.h"
#include "core/grid/derived.h"
#include "core/grid/validate.h"

namespace dog::testing {
namespace {

// Test-setup errors are programming errors in the test: report and abort.
void Require(bool condition, const char* what) {
  if (!condition) {
    std::fprintf(stderr, "GridBuilder: %s\n", what);
    std::abort();
  }
}

Grid CreateOrDie(int rows, int cols, float cell_size_m) {
  absl::StatusOr<Grid> grid =
      Grid::Create(GridGeometry{.rows = rows, .cols = cols, .cell_size_m = cell_size_m});
  if (!grid.ok()) {
    std::fprintf(stderr, "GridBuilder: %s\n", std::string(grid.status().message()).c_str());
    std::abort();
  }
  return *std::move(grid);
}

bool ValidValues(const CellValues& v) {
  const float all[] = {v.occ_mass, v.free_mass, v.vel_x, v.vel_y, v.var_vx, v.var_vy, v.cov_vxy};
  for (float x : all) {
    if (!std::isfinite(x)) return false;
  }
  return v.occ_mass >= 0.0f && v.occ_mass <= 1.0f && v.free_mass >= 0.0f && v.free_mass <= 1.0f &&
         v.occ_mass + v.free_mass <= 1.0f && v.var_vx >= 0.0f && v.var_vy >= 0.0f;
}

float Distance(const CellValues& v) {
  return std::sqrt(MahalanobisSquared(v.vel_x, v.vel_y, v.var_vx, v.var_vy, v.cov_vxy));
}

// Uniform in [-1, 1), built from the top 24 bits of the generator (exact in float, portable).
float UniformSigned(std::mt19937_64& rng) {
  return static_cast<float>(rng() >> 40) * 0x1p-23f - 1.0f;
}

}  // namespace

GridBuilder::GridBuilder(int rows, int cols, float cell_size_m)
    : grid_(CreateOrDie(rows, cols, cell_size_m)),
      labels_(grid_.cell_count(), static_cast<uint8_t>(CellLabel::kFreeOrUnknown)) {}

GridBuilder& GridBuilder::Origin(double origin_x_m, double origin_y_m) {
  grid_.set_origin(origin_x_m, origin_y_m);
  return *this;
}

GridBuilder& GridBuilder::Frame(int64_t timestamp_us, uint64_t frame_index, std::string source_id) {
  grid_.timestamp_us = timestamp_us;
  grid_.frame_index = frame_index;
  grid_.source_id = std::move(source_id);
  return *this;
}

GridBuilder& GridBuilder::Ego(double x_m, double y_m, double yaw_rad) {
  grid_.ego = EgoPose{.x_m = x_m, .y_m = y_m, .yaw_rad = yaw_rad};
  return *this;
}

GridBuilder& GridBuilder::Free(float free_mass) {
  Require(free_mass >= 0.0f && free_mass <= 1.0f, "Free: free_mass must be in [0, 1]");
  CellValues values{.free_mass = free_mass};
  BoxSpec box{.row0 = 0,
              .col0 = 0,
              .rows = rows(),
              .cols = cols(),
              .label = CellLabel::kFreeOrUnknown,
              .values = values};
  Paint(box);  // not recorded in boxes_
  return *this;
}

GridBuilder& GridBuilder::AddMovingBox(int row0, int col0, int h, int w, float vx, float vy,
                                       float var, float occ_mass) {
  CellValues values{.occ_mass = occ_mass, .vel_x = vx, .vel_y = vy, .var_vx = var, .var_vy = var};
  Require(ValidValues(values) && var > 0.0f, "AddMovingBox: invalid mass/velocity/variance");
  Require(PignisticOccupancy(values.occ_mass, values.free_mass) >= kDefaultOccupancyThreshold,
          "AddMovingBox: BetP(O) < 0.7, the box would not be occupied");
  Require(Distance(values) >= 3.0f,
          "AddMovingBox: Mahalanobis distance < 3, the box would not read as moving");
  BoxSpec box{.row0 = row0,
              .col0 = col0,
              .rows = h,
              .cols = w,
              .label = CellLabel::kDynamic,
              .values = values};
  Paint(box);
  boxes_.push_back(box);
  return *this;
}

GridBuilder& GridBuilder::AddStaticBox(int row0, int col0, int h, int w, float occ_mass) {
  CellValues values{.occ_mass = occ_mass,
                    .vel_x = kStaticSpeed,
                    .var_vx = kStaticVariance,
                    .var_vy = kStaticVariance};
  Require(ValidValues(values), "AddStaticBox: occ_mass must be in [0, 1]");
  Require(PignisticOccupancy(values.occ_mass, values.free_mass) >= kDefaultOccupancyThreshold,
          "AddStaticBox: BetP(O) < 0.7, the box would not be occupied");
  BoxSpec box{.row0 = row0,
              .col0 = col0,
              .rows = h,
              .cols = w,
              .label = CellLabel::kStatic,
              .values = values};
  Paint(box);
  boxes_.push_back(box);
  return *this;
}

GridBuilder& GridBuilder::AddClutter(int row0, int col0, int h, int w, float vx, float vy,
                                     float var, float occ_mass) {
  CellValues values{.occ_mass = occ_mass, .vel_x = vx, .vel_y = vy, .var_vx = var, .var_vy = var};
  Require(ValidValues(values) && var > 0.0f, "AddClutter: invalid mass/velocity/variance");
  Require(PignisticOccupancy(values.occ_mass, values.free_mass) >= kDefaultOccupancyThreshold,
          "AddClutter: BetP(O) < 0.7, the patch would not be occupied");
  Require(Distance(values) < 3.0f,
          "AddClutter: Mahalanobis distance >= 3, the patch would read as moving");
  BoxSpec box{.row0 = row0,
              .col0 = col0,
              .rows = h,
              .cols = w,
              .label = CellLabel::kStatic,
              .clutter = true,
              .values = values};
  Paint(box);
  boxes_.push_back(box);
  return *this;
}

GridBuilder& GridBuilder::AddUnknown(int row0, int col0, int h, int w) {
  BoxSpec box{.row0 = row0,
              .col0 = col0,
              .rows = h,
              .cols = w,
              .label = CellLabel::kFreeOrUnknown,
              .values = CellValues{}};
  Paint(box);
  boxes_.push_back(box);
  return *this;
}

GridBuilder& GridBuilder::AddBox(int row0, int col0, int h, int w, const CellValues& values,
                                 CellLabel label) {
  Require(ValidValues(values), "AddBox: values are not a valid DOG cell");
  BoxSpec box{.row0 = row0, .col0 = col0, .rows = h, .cols = w, .label = label, .values = values};
  Paint(box);
  boxes_.push_back(box);
  return *this;
}

GridBuilder& GridBuilder::Noise(const NoiseSpec& noise) {
  Require(noise.mass_jitter >= 0.0f && noise.velocity_jitter >= 0.0f &&
              noise.variance_jitter >= 0.0f && noise.variance_jitter <= 1.0f,
          "Noise: jitters must be >= 0 (variance_jitter <= 1)");
  noise_ = noise;
  noise_enabled_ = true;
  return *this;
}

void GridBuilder::Paint(const BoxSpec& box) {
  Require(box.rows >= 0 && box.cols >= 0, "box height and width must be >= 0");
  const int r0 = std::max(box.row0, 0);
  const int c0 = std::max(box.col0, 0);
  // 64-bit ends: row0 + rows may exceed int for extreme arguments.
  const int r1 = static_cast<int>(std::min<int64_t>(int64_t{box.row0} + box.rows, rows()));
  const int c1 = static_cast<int>(std::min<int64_t>(int64_t{box.col0} + box.cols, cols()));
  const CellValues& v = box.values;
  for (int r = r0; r < r1; ++r) {
    for (int c = c0; c < c1; ++c) {
      grid_.at(Channel::kOccMass, r, c) = v.occ_mass;
      grid_.at(Channel::kFreeMass, r, c) = v.free_mass;
      grid_.at(Channel::kVelX, r, c) = v.vel_x;
      grid_.at(Channel::kVelY, r, c) = v.vel_y;
      grid_.at(Channel::kVarVx, r, c) = v.var_vx;
      grid_.at(Channel::kVarVy, r, c) = v.var_vy;
      grid_.at(Channel::kCovVxy, r, c) = v.cov_vxy;
      labels_[static_cast<std::size_t>(r) * cols() + c] = static_cast<uint8_t>(box.label);
    }
  }
}

Grid GridBuilder::Build() const {
  Grid grid = grid_;
  if (noise_enabled_) ApplyNoise(noise_, grid);
  const absl::Status valid =
      ValidateGrid(grid, ValidationOptions{.mass_tolerance = 0.0f, .variance_tolerance = 0.0f});
  Require(valid.ok(), "Build: the grid does not validate (builder bug)");
  return grid;
}

void GridBuilder::ApplyNoise(const NoiseSpec& noise, Grid& grid) {
  std::mt19937_64 rng(noise.seed);
  auto occ = grid.plane(Channel::kOccMass);
  auto fre = grid.plane(Channel::kFreeMass);
  auto vx = grid.plane(Channel::kVelX);
  auto vy = grid.plane(Channel::kVelY);
  auto var_x = grid.plane(Channel::kVarVx);
  auto var_y = grid.plane(Channel::kVarVy);
  auto cov = grid.plane(Channel::kCovVxy);
  for (std::size_t i = 0; i < grid.cell_count(); ++i) {
    // Five draws per cell, always, so the stream does not depend on the content.
    const float n_occ = UniformSigned(rng);
    const float n_free = UniformSigned(rng);
    const float n_vx = UniformSigned(rng);
    const float n_vy = UniformSigned(rng);
    const float n_var = UniformSigned(rng);
    const bool occupied = PignisticOccupancy(occ[i], fre[i]) >= kDefaultOccupancyThreshold;
    const float o = std::clamp(occ[i] + noise.mass_jitter * n_occ, 0.0f, 1.0f);
    float f = std::clamp(fre[i] + noise.mass_jitter * n_free, 0.0f, 1.0f - o);
    while (o + f > 1.0f) f = std::nextafter(f, 0.0f);  // 1 - o may round up
    occ[i] = o;
    fre[i] = f;
    if (occupied) {
      vx[i] += noise.velocity_jitter * n_vx;
      vy[i] += noise.velocity_jitter * n_vy;
    }
    // One common factor keeps the correlation coefficient (and so definiteness) unchanged.
    const float k = 1.0f + noise.variance_jitter * n_var;
    var_x[i] *= k;
    var_y[i] *= k;
    cov[i] *= k;
  }
}

std::vector<BoxSpec> GridBuilder::moving_boxes() const {
  std::vector<BoxSpec> out;
  for (const BoxSpec& box : boxes_) {
    if (box.label == CellLabel::kDynamic) out.push_back(box);
  }
  return out;
}

GridBuilder MakeDemoScene(int rows, int cols, uint64_t seed) {
  GridBuilder builder(rows, cols);
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ull);
  // Fractions of the grid -> cells, at least one cell; `jitter` moves by up to 2 % of the grid.
  auto cells = [](double fraction, int dim) {
    return std::max(1, static_cast<int>(std::lround(fraction * dim)));
  };
  auto at = [&](double fraction, int dim) {
    const double j = 0.02 * UniformSigned(rng);
    return static_cast<int>(std::lround((fraction + j) * dim));
  };
  auto speed = [&](float v) { return v * (1.0f + 0.1f * UniformSigned(rng)); };

  builder.Free();
  builder.AddUnknown(0, 0, cells(0.05, rows), cols);  // far band
  builder.AddStaticBox(cells(0.1, rows), cells(0.03, cols), cells(0.8, rows),
                       cells(0.03, cols));  // wall
  builder.AddStaticBox(at(0.6, rows), at(0.12, cols), cells(0.12, rows),
                       cells(0.05, cols));  // parked car
  builder.AddMovingBox(at(0.2, rows), at(0.3, cols), cells(0.04, rows), cells(0.1, cols),
                       speed(8.0f), 0.0f);  // +x
  builder.AddMovingBox(at(0.4, rows), at(0.55, cols), cells(0.04, rows), cells(0.1, cols),
                       speed(-6.0f), 0.0f);  // -x
  builder.AddMovingBox(at(0.6, rows), at(0.8, cols), cells(0.1, rows), cells(0.04, cols), 0.0f,
                       speed(5.0f));  // +y
  builder.AddClutter(at(0.85, rows), at(0.4, cols), cells(0.04, rows), cells(0.06, cols),
                     speed(4.0f), speed(-3.0f));
  builder.AddClutter(at(0.3, rows), at(0.75, cols), cells(0.05, rows), cells(0.04, cols),
                     speed(-2.0f), speed(5.0f));
  builder.Noise(NoiseSpec{.seed = seed});
  return builder;
}

Grid MakeDemoGrid(int rows, int cols, uint64_t seed) {
  return MakeDemoScene(rows, cols, seed).Build();
}

}  // namespace dog::testing
