#include "core/objects/objects.h"

#include <cmath>
#include <memory>
#include <numbers>
#include <utility>
#include <vector>

#include "core/baseline/nuss_baseline.h"
#include "gtest/gtest.h"
#include "tests/util/grid_builder.h"

namespace dog {
namespace {

constexpr double kPi = std::numbers::pi;

Grid MakeGrid(int rows, int cols) {
  absl::StatusOr<Grid> grid = Grid::Create(
      {.rows = rows, .cols = cols, .cell_size_m = 0.2f, .origin_x_m = 10.0, .origin_y_m = -4.0});
  EXPECT_TRUE(grid.ok()) << grid.status();
  return *std::move(grid);
}

// Paints a box of cluster `id` moving at (vx, vy).
void PaintBox(Grid& grid, std::vector<uint32_t>& ids, uint32_t id, int r0, int c0, int h, int w,
              float vx, float vy) {
  for (int r = r0; r < r0 + h; ++r) {
    for (int c = c0; c < c0 + w; ++c) {
      ids[r * grid.cols() + c] = id;
      grid.at(Channel::kVelX, r, c) = vx;
      grid.at(Channel::kVelY, r, c) = vy;
    }
  }
}

TEST(ExtractObjectsTest, CountCentroidVelocityHeadingAndHull) {
  Grid grid = MakeGrid(12, 16);
  std::vector<uint32_t> ids(grid.cell_count(), 0);
  PaintBox(grid, ids, 1, 1, 2, 3, 4, -1.0f, -1.0f);  // rows 1..3, cols 2..5
  PaintBox(grid, ids, 2, 6, 9, 2, 2, 2.0f, 0.0f);    // rows 6..7, cols 9..10
  grid.at(Channel::kVelX, 6, 9) = 4.0f;              // mean vx (4 + 2 + 2 + 2) / 4 = 2.5
  grid.at(Channel::kVelX, 0, 0) = 50.0f;             // not in any cluster: ignored

  const std::vector<DynamicObject> objects = ExtractObjects(grid, ids);
  ASSERT_EQ(objects.size(), 2u);
  const GridGeometry& g = grid.geometry();

  const DynamicObject& a = objects[0];
  EXPECT_EQ(a.id, 1u);
  ASSERT_EQ(a.cells.size(), 12u);
  EXPECT_TRUE(std::is_sorted(a.cells.begin(), a.cells.end()));
  EXPECT_EQ(a.cells.front(), 1 * 16 + 2);
  EXPECT_NEAR(a.centroid.x, g.CellCenterX(3.5), 1e-12);  // mean col 3.5
  EXPECT_NEAR(a.centroid.y, g.CellCenterY(2.0), 1e-12);  // mean row 2
  EXPECT_DOUBLE_EQ(a.mean_vx, -1.0);
  EXPECT_DOUBLE_EQ(a.mean_vy, -1.0);
  EXPECT_DOUBLE_EQ(a.heading_velocity_rad, -3.0 * kPi / 4.0);
  ASSERT_EQ(a.hull.size(), 4u);
  EXPECT_DOUBLE_EQ(a.hull[0].x, g.CellCenterX(2));
  EXPECT_DOUBLE_EQ(a.hull[0].y, g.CellCenterY(3));
  EXPECT_DOUBLE_EQ(a.hull[2].x, g.CellCenterX(5));
  EXPECT_DOUBLE_EQ(a.hull[2].y, g.CellCenterY(1));
  EXPECT_FALSE(a.heading_cnn_rad.has_value());
  EXPECT_EQ(a.score, 0.0f);

  const DynamicObject& b = objects[1];
  EXPECT_EQ(b.id, 2u);
  EXPECT_EQ(b.cells.size(), 4u);
  EXPECT_DOUBLE_EQ(b.mean_vx, 2.5);
  EXPECT_DOUBLE_EQ(b.mean_vy, 0.0);
  EXPECT_DOUBLE_EQ(b.heading_velocity_rad, 0.0);
  EXPECT_NEAR(b.centroid.x, g.CellCenterX(9.5), 1e-12);
  EXPECT_NEAR(b.centroid.y, g.CellCenterY(6.5), 1e-12);
}

TEST(ExtractObjectsTest, KeepsGivenIdsSortedAndHandlesEmptyPlane) {
  Grid grid = MakeGrid(6, 6);
  std::vector<uint32_t> ids(grid.cell_count(), 0);
  EXPECT_TRUE(ExtractObjects(grid, ids).empty());
  PaintBox(grid, ids, 7, 0, 0, 1, 1, 0.0f, 1.0f);
  PaintBox(grid, ids, 3, 4, 4, 1, 2, -2.0f, 0.0f);
  const std::vector<DynamicObject> objects = ExtractObjects(grid, ids);
  ASSERT_EQ(objects.size(), 2u);
  EXPECT_EQ(objects[0].id, 3u);
  EXPECT_DOUBLE_EQ(objects[0].heading_velocity_rad, kPi);  // moving along -x
  EXPECT_EQ(objects[0].hull.size(), 2u);
  EXPECT_EQ(objects[1].id, 7u);
  EXPECT_DOUBLE_EQ(objects[1].heading_velocity_rad, kPi / 2.0);
  EXPECT_EQ(objects[1].hull.size(), 1u);
}

TEST(ExtractObjectsDeathTest, WrongPlaneSizeIsAProgrammingError) {
  const Grid grid = MakeGrid(4, 4);
  const std::vector<uint32_t> ids(15, 0);
  EXPECT_DEATH(ExtractObjects(grid, ids), "cluster_ids.size");
}

TEST(ExtractObjectsDeathTest, SparseCellsOutOfOrderOrOutsideAreAProgrammingError) {
  const Grid grid = MakeGrid(4, 5);
  EXPECT_DEATH(ExtractObjects(grid, DynamicCellClusters{.cells = {3, 2}, .ids = {1, 1}}),
               "ascending");
  EXPECT_DEATH(ExtractObjects(grid, DynamicCellClusters{.cells = {20}, .ids = {1}}), "inside");
  EXPECT_DEATH(ExtractObjects(grid, DynamicCellClusters{.cells = {1}, .ids = {}}), "ids.size");
}

TEST(MeanHeadingTest, KnownAnswers) {
  std::vector<float> sin_plane(8, 0.0f);
  std::vector<float> cos_plane(8, 0.0f);
  auto set = [&](int cell, double heading) {
    sin_plane[cell] = static_cast<float>(std::sin(heading));
    cos_plane[cell] = static_cast<float>(std::cos(heading));
  };
  set(0, kPi / 3);
  set(1, kPi / 3);
  const int same[] = {0, 1};
  EXPECT_NEAR(*MeanHeading(same, sin_plane, cos_plane), kPi / 3, 1e-6);

  // Across the +-pi seam the mean is pi, not 0.
  set(2, kPi - 0.1);
  set(3, -kPi + 0.1);
  const int seam[] = {2, 3};
  EXPECT_NEAR(std::abs(*MeanHeading(seam, sin_plane, cos_plane)), kPi, 1e-6);

  set(4, 0.2);
  set(5, 0.4);
  set(6, 0.9);
  const int three[] = {4, 5, 6};
  const double expected = std::atan2(std::sin(0.2) + std::sin(0.4) + std::sin(0.9),
                                     std::cos(0.2) + std::cos(0.4) + std::cos(0.9));
  EXPECT_NEAR(*MeanHeading(three, sin_plane, cos_plane), expected, 1e-6);

  EXPECT_FALSE(MeanHeading({}, sin_plane, cos_plane).has_value());
  const int unset[] = {7};  // sin = cos = 0
  EXPECT_FALSE(MeanHeading(unset, sin_plane, cos_plane).has_value());
  sin_plane[6] = 0.0f;
  cos_plane[6] = 1.0f;
  sin_plane[7] = 0.0f;
  cos_plane[7] = -1.0f;
  const int opposite[] = {6, 7};
  EXPECT_FALSE(MeanHeading(opposite, sin_plane, cos_plane).has_value());
}

// Baseline -> clustering -> objects on the shared demo scene: one object per moving vehicle,
// heading from the painted velocity.
TEST(ObjectsPipelineTest, DemoSceneVehiclesBecomeObjects) {
  const testing::GridBuilder scene = testing::MakeDemoScene(160, 200, 11);
  const Grid grid = scene.Build();
  std::vector<uint8_t> labels(grid.cell_count());
  ASSERT_TRUE(ClassifyBaseline(grid, {}, labels).ok());
  absl::StatusOr<std::vector<uint32_t>> ids = ClusterDynamicCells(grid.geometry(), labels, {});
  ASSERT_TRUE(ids.ok()) << ids.status();
  const std::vector<DynamicObject> objects = ExtractObjects(grid, *ids);
  // The sparse form, as the servers run it, gives the same objects.
  absl::StatusOr<DynamicCellClusters> sparse =
      ClusterDynamicCellsSparse(grid.geometry(), labels, {});
  ASSERT_TRUE(sparse.ok()) << sparse.status();
  const std::vector<DynamicObject> from_sparse = ExtractObjects(grid, *sparse);
  ASSERT_EQ(from_sparse.size(), objects.size());
  for (std::size_t k = 0; k < objects.size(); ++k) {
    EXPECT_EQ(from_sparse[k].id, objects[k].id);
    EXPECT_EQ(from_sparse[k].cells, objects[k].cells);
    EXPECT_EQ(from_sparse[k].centroid.x, objects[k].centroid.x);
    EXPECT_EQ(from_sparse[k].centroid.y, objects[k].centroid.y);
    EXPECT_EQ(from_sparse[k].mean_vx, objects[k].mean_vx);
    EXPECT_EQ(from_sparse[k].mean_vy, objects[k].mean_vy);
    EXPECT_EQ(from_sparse[k].hull.size(), objects[k].hull.size());
  }
  const std::vector<testing::BoxSpec> boxes = scene.moving_boxes();
  ASSERT_EQ(objects.size(), boxes.size());
  for (const testing::BoxSpec& box : boxes) {
    const double cx = grid.geometry().CellCenterX(box.col0 + (box.cols - 1) / 2.0);
    const double cy = grid.geometry().CellCenterY(box.row0 + (box.rows - 1) / 2.0);
    int matches = 0;
    for (const DynamicObject& o : objects) {
      if (std::abs(o.centroid.x - cx) > 0.5 || std::abs(o.centroid.y - cy) > 0.5) continue;
      ++matches;
      EXPECT_EQ(o.cells.size(), static_cast<std::size_t>(box.rows * box.cols));
      const double heading = std::atan2(box.values.vel_y, box.values.vel_x);
      EXPECT_NEAR(std::remainder(o.heading_velocity_rad - heading, 2 * kPi), 0.0, 0.05);
    }
    EXPECT_EQ(matches, 1) << "box at " << box.row0 << "," << box.col0;
  }
}

// A grid whose velocities are still in wire form (what dogserve holds for a cuda model) gives the
// objects of its decoded twin, and ExtractObjects leaves those planes undecoded.
TEST(ExtractObjectsTest, PendingVelocitiesGiveTheDecodedAnswerAndStayPending) {
  const testing::GridBuilder scene = testing::MakeDemoScene(160, 200, 11);
  const Grid decoded_source = scene.Build();
  Grid pending = decoded_source;
  Grid decoded = decoded_source;
  auto wire = std::make_shared<WirePlanes>();
  wire->dtype.fill(PlaneDtype::kFloat32);
  for (Channel ch : {Channel::kVelX, Channel::kVelY}) {
    const int c = static_cast<int>(ch);
    const AffineMap map = Uint8RangeFor(-20.0f, 20.0f);
    wire->dtype[c] = PlaneDtype::kUint8;
    wire->scale[c] = map.scale;
    wire->offset[c] = map.offset;
    wire->bytes[c] =
        EncodePlane(decoded_source.plane(ch), PlaneDtype::kUint8, map.scale, map.offset);
    const WirePlaneView view{PlaneDtype::kUint8, wire->bytes[c], map.scale, map.offset};
    ASSERT_TRUE(DecodePlane(view, "v", decoded.plane(ch)).ok());
  }
  pending.set_wire_planes(std::move(wire));
  pending.DecodeOnFirstRead(Channel::kVelX);
  pending.DecodeOnFirstRead(Channel::kVelY);

  std::vector<uint8_t> labels(decoded.cell_count());
  ASSERT_TRUE(ClassifyBaseline(decoded, {}, labels).ok());
  const std::vector<uint32_t> ids = *ClusterDynamicCells(decoded.geometry(), labels, {});
  const Grid& reader = pending;
  const std::vector<DynamicObject> got = ExtractObjects(reader, ids);
  EXPECT_TRUE(reader.is_pending(Channel::kVelX));
  EXPECT_TRUE(reader.is_pending(Channel::kVelY));
  const std::vector<DynamicObject> want = ExtractObjects(decoded, ids);
  ASSERT_EQ(got.size(), want.size());
  ASSERT_FALSE(want.empty());
  for (std::size_t k = 0; k < want.size(); ++k) {
    EXPECT_EQ(got[k].cells, want[k].cells);
    EXPECT_EQ(got[k].mean_vx, want[k].mean_vx);
    EXPECT_EQ(got[k].mean_vy, want[k].mean_vy);
    EXPECT_EQ(got[k].heading_velocity_rad, want[k].heading_velocity_rad);
  }
}

}  // namespace
}  // namespace dog
