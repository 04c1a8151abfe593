// Geometry, lidar ray casting and the inverse sensor model: known answers.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "sim/common/normal_table.h"
#include "sim/scene/geometry.h"
#include "sim/sensor/inverse_sensor_model.h"
#include "sim/sensor/lidar.h"
#include "tests/sim/sim_test_worlds.h"

namespace dog::sim {
namespace {

TEST(GeometryTest, RayPolygonEntryAndExit) {
  const Polygon box = BoxCorners(Vec2(5.0, 0.0), 0.0, 2.0, 2.0);  // x in [4, 6]
  auto span = IntersectRayPolygon(Vec2(0, 0), Vec2(1, 0), box);
  ASSERT_TRUE(span.has_value());
  EXPECT_NEAR(span->t_in, 4.0, 1e-12);
  EXPECT_NEAR(span->t_out, 6.0, 1e-12);
  EXPECT_FALSE(IntersectRayPolygon(Vec2(0, 0), Vec2(-1, 0), box).has_value());
  EXPECT_FALSE(IntersectRayPolygon(Vec2(0, 0), Vec2(0, 1), box).has_value());
  auto inside = IntersectRayPolygon(Vec2(5, 0), Vec2(0, 1), box);
  ASSERT_TRUE(inside.has_value());
  EXPECT_NEAR(inside->t_in, 0.0, 1e-12);
  EXPECT_NEAR(inside->t_out, 1.0, 1e-12);
}

TEST(GeometryTest, DilateMovesEveryEdgeOut) {
  const Polygon d = DilatePolygon(BoxCorners(Vec2(0, 0), 0.3, 4.0, 2.0), 0.5);
  const Bounds b = PolygonBounds(DilatePolygon(BoxCorners(Vec2(0, 0), 0.0, 4.0, 2.0), 0.5));
  EXPECT_NEAR(b.max.x(), 2.5, 1e-9);
  EXPECT_NEAR(b.max.y(), 1.5, 1e-9);
  EXPECT_TRUE(PointInPolygon(Vec2(0, 0), d));
  EXPECT_EQ(d.size(), 4u);
}

TEST(NormalTableTest, MomentsOfTheTable) {
  const NormalTable& t = NormalTable::Get();
  double m = 0, v = 0;
  for (uint32_t i = 0; i < 65536; ++i) {
    m += t.Sample(i);
    v += double(t.Sample(i)) * t.Sample(i);
  }
  EXPECT_NEAR(m / 65536, 0.0, 1e-5);
  EXPECT_NEAR(v / 65536, 1.0, 5e-3);
  EXPECT_NEAR(InverseNormalCdf(0.975), 1.959963985, 1e-8);
}

TEST(LidarTest, NoiseFreeRangesMatchGeometry) {
  World w = testing::EmptyWorld();
  w.AddStatic(BoxCorners(Vec2(10.0, 0.0), 0.0, 1.0, 4.0), StaticKind::kWall);  // face at x = 9.5
  LidarParams p;
  p.range_noise_m = 0;
  p.dropout_prob = 0;
  p.spurious_prob = 0;
  Rng rng(1);
  const LidarScan scan = ScanWorld(w, p, rng);
  ASSERT_EQ(scan.range_m.size(), 1440u);
  EXPECT_NEAR(scan.range_m[0], 9.5, 1e-5);  // beam 0 points along +x
  for (int b = 0; b < 1440; ++b) {
    const double a = b * scan.angle_step_rad;
    const double expect = TraceSolid(w, Vec2(0, 0), Vec2(std::cos(a), std::sin(a)), p.max_range_m);
    if (std::isfinite(expect)) {
      EXPECT_NEAR(scan.range_m[b], expect, 1e-4) << "beam " << b;
      EXPECT_EQ(scan.source[b], 1);
    } else {
      EXPECT_LT(scan.range_m[b], 0.0f) << "beam " << b;
    }
  }
}

TEST(LidarTest, OcclusionHidesObjectsBehind) {
  World w = testing::EmptyWorld();
  w.AddStatic(BoxCorners(Vec2(6.0, 0.0), 0.0, 0.5, 3.0), StaticKind::kWall);  // front
  Agent car = w.MakeAgent(AgentClass::kCar, -1, 0.0);
  car.pose.position = Vec2(12.0, 0.0);
  car.length_m = 4.0;
  car.width_m = 1.8;
  w.AddAgent(car);  // fully behind the wall as seen from the origin
  LidarParams p;
  p.range_noise_m = 0;
  p.dropout_prob = 0;
  p.spurious_prob = 0;
  Rng rng(2);
  const LidarScan scan = ScanWorld(w, p, rng);
  for (uint8_t s : scan.source) EXPECT_NE(s, 3) << "a return from the hidden car";
  // The measurement grid knows nothing inside the hidden car's footprint.
  SimulatorConfig c = testing::SmallConfig(200);
  GridGeometry g;
  g.rows = g.cols = 200;
  g.cell_size_m = 0.15f;
  g.origin_x_m = -15.0;
  g.origin_y_m = 15.0;
  const MeasurementGrid m = BuildMeasurementGrid(scan, g, c.ism, nullptr);
  int checked = 0;
  for (int r = 0; r < g.rows; ++r) {
    for (int col = 0; col < g.cols; ++col) {
      const Vec2 centre(g.CellCenterX(col), g.CellCenterY(r));
      if (!PointInPolygon(centre, car.Footprint())) continue;
      const size_t i = static_cast<size_t>(r) * g.cols + col;
      EXPECT_EQ(m.occ[i], 0.0f);
      EXPECT_EQ(m.free[i], 0.0f);
      ++checked;
    }
  }
  EXPECT_GT(checked, 200);
}

TEST(InverseSensorModelTest, FreeBeforeHitOccupiedAtHitUnknownBehind) {
  World w = testing::EmptyWorld();
  w.AddStatic(BoxCorners(Vec2(8.25, 0.0), 0.0, 0.5, 20.0), StaticKind::kWall);  // face at x = 8
  LidarParams p;
  p.range_noise_m = 0;
  p.dropout_prob = 0;
  p.spurious_prob = 0;
  Rng rng(3);
  const LidarScan scan = ScanWorld(w, p, rng);
  GridGeometry g;
  g.rows = g.cols = 160;
  g.cell_size_m = 0.15f;
  g.origin_x_m = -12.0;
  g.origin_y_m = 12.0;
  const InverseSensorParams ism;
  const MeasurementGrid m = BuildMeasurementGrid(scan, g, ism, nullptr);
  for (int r = 0; r < g.rows; ++r) {
    for (int c = 0; c < g.cols; ++c) {
      const size_t i = static_cast<size_t>(r) * g.cols + c;
      ASSERT_GE(m.occ[i], 0.0f);
      ASSERT_GE(m.free[i], 0.0f);
      ASSERT_LE(m.occ[i] + m.free[i], 1.0f + 1e-6f);
      const double x = g.CellCenterX(c), y = g.CellCenterY(r);
      const double range = std::hypot(x, y);
      if (x <= 0.5 || std::abs(8.0 * y / x) > 9.0 || range < ism.min_range_m + 0.2) continue;
      // Along the ray through the cell centre the wall is at distance 8 * range / x.
      const double z = 8.0 * range / x;
      if (range < z - 0.5) {
        EXPECT_FLOAT_EQ(m.free[i], ism.p_free) << "free expected at " << x << "," << y;
        EXPECT_EQ(m.occ[i], 0.0f);
      } else if (range > z + 0.5) {
        EXPECT_EQ(m.free[i], 0.0f) << "unknown expected at " << x << "," << y;
        EXPECT_EQ(m.occ[i], 0.0f);
      }
    }
  }
  // The cell holding the wall face on the x axis is occupied.
  const int row = static_cast<int>((g.origin_y_m - 0.0) / g.cell_size_m);
  const int col = static_cast<int>((8.0 - g.origin_x_m) / g.cell_size_m);
  EXPECT_GE(m.occ[static_cast<size_t>(row) * g.cols + col], 0.5f);
}

}  // namespace
}  // namespace dog::sim
