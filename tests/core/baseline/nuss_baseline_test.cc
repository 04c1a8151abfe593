#include "core/baseline/nuss_baseline.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/grid/derived.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/util/grid_builder.h"

namespace dog {
namespace {

using ::testing::HasSubstr;

constexpr uint8_t kFree = static_cast<uint8_t>(CellLabel::kFreeOrUnknown);
constexpr uint8_t kStatic = static_cast<uint8_t>(CellLabel::kStatic);
constexpr uint8_t kDynamic = static_cast<uint8_t>(CellLabel::kDynamic);

struct Cell {
  float occ, free, vx, vy, var_vx, var_vy, cov;
  uint8_t expected_label;  // with default params (BetP >= 0.7, m >= 3)
  float expected_m;        // computed by hand
};

// One row of hand-computed cells. m^2 = (var_vy vx^2 - 2 cov vx vy + var_vx vy^2) / det.
std::vector<Cell> Cells() {
  return {
      // v = (3, 0), Sigma = I: m^2 = 9, m = 3 exactly at the threshold -> dynamic.
      {0.95f, 0.0f, 3.0f, 0.0f, 1.0f, 1.0f, 0.0f, kDynamic, 3.0f},
      // v = (2, 0), Sigma = I: m = 2 -> static.
      {0.95f, 0.0f, 2.0f, 0.0f, 1.0f, 1.0f, 0.0f, kStatic, 2.0f},
      // v = (3, 4), Sigma = I: m = 5.
      {0.95f, 0.0f, 3.0f, 4.0f, 1.0f, 1.0f, 0.0f, kDynamic, 5.0f},
      // v = (0, -6), var_vy = 4: m^2 = 36 / 4 = 9, m = 3 -> dynamic.
      {0.95f, 0.0f, 0.0f, -6.0f, 1.0f, 4.0f, 0.0f, kDynamic, 3.0f},
      // Correlated: v = (2, 2), var 1, cov +0.5: det 0.75, q = 4 - 4 + 4 = 4, m^2 = 16/3.
      {0.95f, 0.0f, 2.0f, 2.0f, 1.0f, 1.0f, 0.5f, kStatic, std::sqrt(16.0f / 3.0f)},
      // Same velocity, cov -0.5: q = 4 + 4 + 4 = 12, m^2 = 16, m = 4 -> dynamic.
      {0.95f, 0.0f, 2.0f, 2.0f, 1.0f, 1.0f, -0.5f, kDynamic, 4.0f},
      // Singular covariance (cov^2 = var_vx var_vy): distance 0 -> static despite the speed.
      {0.95f, 0.0f, 10.0f, 10.0f, 1.0f, 1.0f, 1.0f, kStatic, 0.0f},
      // Zero variance (no particle spread): distance 0 -> static.
      {0.95f, 0.0f, 10.0f, 0.0f, 0.0f, 0.0f, 0.0f, kStatic, 0.0f},
      // Fast but unoccupied (free space): m = 100 but free.
      {0.0f, 0.9f, 10.0f, 0.0f, 0.01f, 0.01f, 0.0f, kFree, 100.0f},
      // Unknown (m(O) = m(F) = 0, BetP 0.5), fast: free/unknown.
      {0.0f, 0.0f, 6.0f, 0.0f, 1.0f, 1.0f, 0.0f, kFree, 6.0f},
      // BetP(O) = 0.7 + 0.5 * 0 = 0.7 exactly at the default threshold -> occupied.
      {0.7f, 0.3f, 0.0f, 0.0f, 1.0f, 1.0f, 0.0f, kStatic, 0.0f},
      // BetP(O) = 0.4 + 0.5 * 0.5 = 0.65 < 0.7 -> free, though m = 3.
      {0.4f, 0.1f, 3.0f, 0.0f, 1.0f, 1.0f, 0.0f, kFree, 3.0f},
  };
}

Grid MakeGrid(const std::vector<Cell>& cells) {
  absl::StatusOr<Grid> grid =
      Grid::Create({.rows = 1, .cols = static_cast<int>(cells.size()), .cell_size_m = 0.15f});
  EXPECT_TRUE(grid.ok()) << grid.status();
  for (int c = 0; c < static_cast<int>(cells.size()); ++c) {
    const Cell& v = cells[c];
    grid->at(Channel::kOccMass, 0, c) = v.occ;
    grid->at(Channel::kFreeMass, 0, c) = v.free;
    grid->at(Channel::kVelX, 0, c) = v.vx;
    grid->at(Channel::kVelY, 0, c) = v.vy;
    grid->at(Channel::kVarVx, 0, c) = v.var_vx;
    grid->at(Channel::kVarVy, 0, c) = v.var_vy;
    grid->at(Channel::kCovVxy, 0, c) = v.cov;
  }
  return *std::move(grid);
}

TEST(NussBaselineTest, HandComputedCells) {
  ASSERT_EQ(PignisticOccupancy(0.7f, 0.3f), 0.7f);  // the boundary cell is exactly on it
  const std::vector<Cell> cells = Cells();
  const Grid grid = MakeGrid(cells);
  std::vector<uint8_t> labels(grid.cell_count(), 0xff);
  std::vector<float> distance(grid.cell_count(), -1.0f);
  ASSERT_TRUE(ClassifyBaseline(grid, BaselineParams{}, labels, distance).ok());
  for (std::size_t i = 0; i < cells.size(); ++i) {
    EXPECT_EQ(labels[i], cells[i].expected_label) << "cell " << i;
    EXPECT_NEAR(distance[i], cells[i].expected_m, 1e-5f) << "cell " << i;
  }
  // Without the distance output the labels are the same.
  std::vector<uint8_t> labels_only(grid.cell_count(), 0xff);
  ASSERT_TRUE(ClassifyBaseline(grid, BaselineParams{}, labels_only).ok());
  EXPECT_EQ(labels_only, labels);
}

TEST(NussBaselineTest, MahalanobisThresholdIsInclusive) {
  // v = (3, 4), Sigma = I: m = 5 exactly.
  const Grid grid = MakeGrid({{0.95f, 0.0f, 3.0f, 4.0f, 1.0f, 1.0f, 0.0f, kDynamic, 5.0f}});
  std::vector<uint8_t> labels(1);
  ASSERT_TRUE(ClassifyBaseline(grid, {.mahalanobis_threshold = 5.0f}, labels).ok());
  EXPECT_EQ(labels[0], kDynamic);
  ASSERT_TRUE(
      ClassifyBaseline(grid, {.mahalanobis_threshold = std::nextafter(5.0f, 6.0f)}, labels).ok());
  EXPECT_EQ(labels[0], kStatic);
}

TEST(NussBaselineTest, OccupancyThresholdIsInclusive) {
  // BetP(O) = 0.5 + 0.5 * 0.5 = 0.75 exactly (all values binary-exact).
  const Grid grid = MakeGrid({{0.5f, 0.0f, 6.0f, 0.0f, 1.0f, 1.0f, 0.0f, kDynamic, 6.0f}});
  std::vector<uint8_t> labels(1);
  ASSERT_TRUE(ClassifyBaseline(grid, {.occupancy_threshold = 0.75f}, labels).ok());
  EXPECT_EQ(labels[0], kDynamic);
  ASSERT_TRUE(
      ClassifyBaseline(grid, {.occupancy_threshold = std::nextafter(0.75f, 1.0f)}, labels).ok());
  EXPECT_EQ(labels[0], kFree);
}

TEST(NussBaselineTest, RejectsBadParamsNamingThem) {
  const Grid grid = MakeGrid(Cells());
  std::vector<uint8_t> labels(grid.cell_count());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (float t : {-0.01f, 1.01f, nan, inf}) {
    absl::Status s = ClassifyBaseline(grid, {.occupancy_threshold = t}, labels);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << t;
    EXPECT_THAT(s.message(), HasSubstr("occupancy_threshold"));
  }
  for (float t : {-1.0f, nan, inf}) {
    absl::Status s = CheckBaselineParams({.mahalanobis_threshold = t});
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << t;
    EXPECT_THAT(s.message(), HasSubstr("mahalanobis_threshold"));
  }
  EXPECT_TRUE(
      CheckBaselineParams({.occupancy_threshold = 0.0f, .mahalanobis_threshold = 0.0f}).ok());
  EXPECT_TRUE(CheckBaselineParams({.occupancy_threshold = 1.0f}).ok());
}

TEST(NussBaselineTest, RejectsWrongSpanSizes) {
  const Grid grid = MakeGrid(Cells());
  std::vector<uint8_t> short_labels(grid.cell_count() - 1);
  absl::Status s = ClassifyBaseline(grid, {}, short_labels);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("labels"));
  std::vector<uint8_t> labels(grid.cell_count());
  std::vector<float> distance(grid.cell_count() + 1);
  s = ClassifyBaseline(grid, {}, labels, distance);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("distance"));
}

TEST(NussBaselineTest, DemoSceneMatchesIntendedLabels) {
  const testing::GridBuilder scene = testing::MakeDemoScene(120, 160, 3);
  const Grid grid = scene.Build();
  std::vector<uint8_t> labels(grid.cell_count());
  ASSERT_TRUE(ClassifyBaseline(grid, {}, labels).ok());
  std::size_t mismatches = 0;
  std::size_t dynamic = 0;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    mismatches += labels[i] != scene.labels()[i];
    dynamic += labels[i] == kDynamic;
  }
  EXPECT_EQ(mismatches, 0u);
  EXPECT_GT(dynamic, 0u);
}

}  // namespace
}  // namespace dog
