// Known-answer tests of the particle-filter DOG (Nuss et al.) through the whole simulator chain:
// noise-free lidar, inverse sensor model, filter, ground truth.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/grid/derived.h"
#include "sim/filter/particle_filter.h"
#include "sim/scene/scenario_builder.h"
#include "sim/simulator.h"
#include "tests/sim/sim_test_worlds.h"

namespace dog::sim {
namespace {

struct CellStats {
  double mass = 0, vx = 0, vy = 0, maha_sum = 0;
  int cells = 0, cells_above3 = 0;
};

// Occupancy-weighted mean velocity and Mahalanobis statistics over the occupied cells whose
// centre lies in `poly`.
CellStats StatsIn(const Grid& g, const Polygon& poly) {
  CellStats s;
  for (int r = 0; r < g.rows(); ++r) {
    for (int c = 0; c < g.cols(); ++c) {
      const Vec2 p(g.geometry().CellCenterX(c), g.geometry().CellCenterY(r));
      if (!PointInPolygon(p, poly)) continue;
      const float occ = g.at(Channel::kOccMass, r, c), fr = g.at(Channel::kFreeMass, r, c);
      if (PignisticOccupancy(occ, fr) < kDefaultOccupancyThreshold) continue;
      s.mass += occ;
      s.vx += occ * g.at(Channel::kVelX, r, c);
      s.vy += occ * g.at(Channel::kVelY, r, c);
      const float m = std::sqrt(MahalanobisSquared(
          g.at(Channel::kVelX, r, c), g.at(Channel::kVelY, r, c), g.at(Channel::kVarVx, r, c),
          g.at(Channel::kVarVy, r, c), g.at(Channel::kCovVxy, r, c)));
      s.maha_sum += m;
      ++s.cells;
      if (m >= 3.0f) ++s.cells_above3;
    }
  }
  if (s.mass > 0) {
    s.vx /= s.mass;
    s.vy /= s.mass;
  }
  return s;
}

void ExpectValidMasses(const Grid& g) {
  const auto occ = g.plane(Channel::kOccMass), fr = g.plane(Channel::kFreeMass);
  const auto vxx = g.plane(Channel::kVarVx), vyy = g.plane(Channel::kVarVy);
  for (size_t i = 0; i < g.cell_count(); ++i) {
    ASSERT_TRUE(occ[i] >= 0.0f && occ[i] <= 1.0f) << "m(O) " << occ[i] << " at " << i;
    ASSERT_TRUE(fr[i] >= 0.0f && fr[i] <= 1.0f) << "m(F) " << fr[i] << " at " << i;
    ASSERT_LE(occ[i] + fr[i], 1.0f + 1e-6f) << "at " << i;
    ASSERT_TRUE(vxx[i] >= 0.0f && vyy[i] >= 0.0f) << "variance at " << i;
    for (int ch = 0; ch < kNumChannels; ++ch) {
      ASSERT_TRUE(std::isfinite(g.plane(static_cast<Channel>(ch))[i])) << "channel " << ch;
    }
  }
}

// A car crossing the field of view at constant velocity (7, 2) m/s.
World MovingCarWorld() {
  World w = testing::EmptyWorld();
  const Vec2 start(-9.0, 4.0), v(7.0, 2.0);
  const int path = AddPath(w, LinePoints(start, start + 10.0 * v, 1.0));
  Agent car = w.MakeAgent(AgentClass::kCar, path, v.norm());
  car.length_m = 4.5;
  car.width_m = 1.8;
  car.speed_mps = v.norm();
  w.AddAgent(car);
  return w;
}

TEST(ParticleFilterTest, SingleObjectAtConstantVelocityConverges) {
  // Contract: after 20 frames (2 s) the occupancy-weighted mean velocity over the car's occupied
  // cells is within 0.75 m/s of the truth per axis, and their mean Mahalanobis distance from zero
  // velocity is >= 1.7 (a 7.3 m/s car keeps a velocity spread of a few m/s: with the published
  // process noise a lidar-only DOG separates it from zero by about 2 sigma, which is exactly why
  // the 3-sigma baseline misses slower objects).
  SimulatorConfig c = testing::SmallConfig(180);
  auto sim = Simulator::CreateWithWorld(c, MovingCarWorld());
  ASSERT_TRUE(sim.ok()) << sim.status();
  SimFrame f = (*sim)->NewFrame();
  for (int k = 0; k < 20; ++k) ASSERT_TRUE((*sim)->Next(&f).ok());
  const Agent& car = (*sim)->world().agents.at(0);
  const CellStats s = StatsIn(f.grid, DilatePolygon(car.Footprint(), 0.3));
  ASSERT_GE(s.cells, 10);
  EXPECT_NEAR(s.vx, 7.0, 0.75);
  EXPECT_NEAR(s.vy, 2.0, 0.75);
  EXPECT_GE(s.maha_sum / s.cells, 1.7);
}

TEST(ParticleFilterTest, StaticWallHasSmallVelocityAndMahalanobis) {
  World w = testing::EmptyWorld();
  AddWall(w, Vec2(6.0, -5.0), Vec2(6.0, 5.0), 0.3);
  AddWall(w, Vec2(-5.0, 7.0), Vec2(5.0, 7.0), 0.3);
  SimulatorConfig c = testing::SmallConfig(180);
  auto sim = Simulator::CreateWithWorld(c, std::move(w));
  ASSERT_TRUE(sim.ok()) << sim.status();
  SimFrame f = (*sim)->NewFrame();
  for (int k = 0; k < 20; ++k) ASSERT_TRUE((*sim)->Next(&f).ok());
  for (const StaticObstacle& o : (*sim)->world().statics) {
    const CellStats s = StatsIn(f.grid, DilatePolygon(o.polygon, 0.3));
    ASSERT_GE(s.cells, 30);
    // Contract: |mean velocity| < 0.5 m/s, mean Mahalanobis < 1.5, < 5% of cells at m >= 3.
    EXPECT_LT(std::hypot(s.vx, s.vy), 0.5);
    EXPECT_LT(s.maha_sum / s.cells, 1.5);
    EXPECT_LE(s.cells_above3, s.cells / 20);
  }
}

TEST(ParticleFilterTest, MassesValidOnEveryFrameOfABusyScene) {
  SimulatorConfig c = testing::SmallConfig(200);
  c.scenario = "downtown";
  c.seed = 5;
  c.lidar = LidarParams{};  // with noise, dropouts, spurious returns and vegetation
  c.scene_warmup_s = 5.0;
  auto sim = Simulator::Create(c);
  ASSERT_TRUE(sim.ok()) << sim.status();
  SimFrame f = (*sim)->NewFrame();
  for (int k = 0; k < 15; ++k) {
    ASSERT_TRUE((*sim)->Next(&f).ok());
    ExpectValidMasses(f.grid);
    EXPECT_EQ(f.grid.frame_index, static_cast<uint64_t>(k));
  }
}

TEST(ParticleFilterTest, ResultDoesNotDependOnThreadCount) {
  SimulatorConfig c = testing::SmallConfig(120);
  c.filter.persistent_particles = 60'000;
  c.filter.newborn_particles = 6'000;
  std::vector<std::vector<float>> planes[2];
  for (int run = 0; run < 2; ++run) {
    c.threads = run + 1;
    auto sim = Simulator::CreateWithWorld(c, MovingCarWorld());
    ASSERT_TRUE(sim.ok());
    SimFrame f = (*sim)->NewFrame();
    for (int k = 0; k < 6; ++k) ASSERT_TRUE((*sim)->Next(&f).ok());
    for (int ch = 0; ch < kNumChannels; ++ch) {
      const auto p = f.grid.plane(static_cast<Channel>(ch));
      planes[run].emplace_back(p.begin(), p.end());
    }
  }
  for (int ch = 0; ch < kNumChannels; ++ch) EXPECT_EQ(planes[0][ch], planes[1][ch]) << ch;
}

TEST(ParticleFilterTest, EgoMotionShiftsByWholeCellsAndKeepsWallInPlace) {
  // The ego drives past a long wall at 10 m/s. Contract: the origin moves by whole cells, the
  // wall stays where it is in the world (occupied cells at y = 6 m beside the ego) and its
  // velocity across the wall is < 0.5 m/s. Along a uniform wall that extends beyond the grid the
  // velocity is unobservable for a lidar (aperture problem) and drifts towards the ego's speed,
  // because particles moving with the grid are the only ones not flushed out of it;
  // docs/simulator.md discusses this artefact, which the baseline mistakes for motion.
  World w = testing::EmptyWorld();
  const int path = AddPath(w, LinePoints(Vec2(-20, 0), Vec2(80, 0), 1.0));
  SetEgo(w, path, 10.0, 10.0);
  w.ego.speed_mps = 10.0;
  AddWall(w, Vec2(-20.0, 6.0), Vec2(80.0, 6.0), 0.3);
  SimulatorConfig c = testing::SmallConfig(180);
  auto sim = Simulator::CreateWithWorld(c, std::move(w));
  ASSERT_TRUE(sim.ok());
  SimFrame f = (*sim)->NewFrame();
  double last_origin = 0;
  for (int k = 0; k < 25; ++k) {
    ASSERT_TRUE((*sim)->Next(&f).ok());
    const double cells = f.grid.geometry().origin_x_m / c.cell_size_m;
    EXPECT_NEAR(cells, std::round(cells), 1e-6);
    if (k > 0) EXPECT_GT(f.grid.geometry().origin_x_m, last_origin);
    last_origin = f.grid.geometry().origin_x_m;
  }
  const double ex = f.grid.ego.x_m;
  const Polygon near_wall = BoxCorners(Vec2(ex, 6.0), 0.0, 8.0, 0.6);
  const CellStats s = StatsIn(f.grid, near_wall);
  ASSERT_GE(s.cells, 20);
  EXPECT_LT(std::abs(s.vy), 0.5);
  // Nothing occupied where there is no wall (y = 2 .. 5 m beside the ego).
  const CellStats gap = StatsIn(f.grid, BoxCorners(Vec2(ex, 3.5), 0.0, 8.0, 3.0));
  EXPECT_EQ(gap.cells, 0);
}

TEST(ParticleFilterTest, RejectsBadParametersAndFractionalShifts) {
  DogFilterParams p;
  p.birth_prob = 0.0f;
  EXPECT_EQ(CheckDogFilterParams(p).code(), absl::StatusCode::kInvalidArgument);
  p = DogFilterParams{};
  p.persistent_particles = 1000;
  p.newborn_particles = 100;
  ThreadPool pool(1);
  GridGeometry g;
  g.rows = g.cols = 32;
  auto filter = ParticleDogFilter::Create(p, g, &pool);
  ASSERT_TRUE(filter.ok());
  MeasurementGrid z;
  z.geometry = g;
  z.geometry.origin_x_m += 0.07;  // not a whole cell
  z.occ.assign(g.cell_count(), 0.0f);
  z.free.assign(g.cell_count(), 0.0f);
  auto grid = Grid::Create(g);
  ASSERT_TRUE(grid.ok());
  EXPECT_EQ((*filter)->Step(z, 0.1, &*grid, nullptr).code(), absl::StatusCode::kInvalidArgument);
  z.geometry = g;
  EXPECT_TRUE((*filter)->Step(z, 0.1, &*grid, nullptr).ok());
  EXPECT_EQ((*filter)->Step(z, -1.0, &*grid, nullptr).code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace dog::sim

namespace dog::sim {
namespace {

TEST(GroundTruthTest, DynamicCellsAreOccupiedAndInsideMovingFootprints) {
  World w = MovingCarWorld();
  Agent parked = w.MakeAgent(AgentClass::kCar, -1, 0.0);
  parked.pose.position = Vec2(3.0, -5.0);
  w.AddAgent(parked);
  SimulatorConfig c = testing::SmallConfig(180);
  auto sim = Simulator::CreateWithWorld(c, std::move(w));
  ASSERT_TRUE(sim.ok());
  SimFrame f = (*sim)->NewFrame();
  for (int k = 0; k < 12; ++k) ASSERT_TRUE((*sim)->Next(&f).ok());
  const GroundTruthFrame& gt = f.truth;
  ASSERT_EQ(gt.objects.size(), 2u);
  const Agent& car = (*sim)->world().agents.at(0);
  const Polygon dilated = DilatePolygon(car.Footprint(), c.truth.footprint_margin_m + 1e-6);
  const Polygon parked_fp = (*sim)->world().agents.at(1).Footprint();
  int dynamic = 0, parked_static = 0;
  for (int r = 0; r < f.grid.rows(); ++r) {
    for (int col = 0; col < f.grid.cols(); ++col) {
      const size_t i = static_cast<size_t>(r) * f.grid.cols() + col;
      const Vec2 p(f.grid.geometry().CellCenterX(col), f.grid.geometry().CellCenterY(r));
      const bool occupied =
          PignisticOccupancy(f.grid.plane(Channel::kOccMass)[i],
                             f.grid.plane(Channel::kFreeMass)[i]) >= kDefaultOccupancyThreshold;
      const auto label = static_cast<CellLabel>(gt.cell_class[i]);
      EXPECT_EQ(label != CellLabel::kFreeOrUnknown, occupied);
      if (label == CellLabel::kDynamic) {
        ++dynamic;
        EXPECT_TRUE(PointInPolygon(p, dilated)) << r << "," << col;
        EXPECT_NEAR(gt.heading[i], std::atan2(2.0, 7.0), 1e-5);
      } else {
        EXPECT_EQ(gt.heading[i], 0.0f);
        if (occupied && PointInPolygon(p, dilated)) ADD_FAILURE() << "moving car cell not dynamic";
      }
      if (label == CellLabel::kStatic && PointInPolygon(p, DilatePolygon(parked_fp, 0.3))) {
        ++parked_static;
      }
    }
  }
  EXPECT_GE(dynamic, 10);
  EXPECT_GE(parked_static, 5);
  for (const TruthObject& o : gt.objects) {
    EXPECT_EQ(o.footprint.size(), 4u);
    if (o.moving) {
      EXPECT_NEAR(o.velocity.x(), 7.0, 1e-6);
      EXPECT_NEAR(o.velocity.y(), 2.0, 1e-6);
    } else {
      EXPECT_EQ(o.velocity.norm(), 0.0);
    }
  }
}

}  // namespace
}  // namespace dog::sim
