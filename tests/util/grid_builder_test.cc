#include "tests/util/grid_builder.h"

#include <cmath>
#include <cstring>
#include <vector>

#include "core/grid/derived.h"
#include "core/grid/validate.h"
#include "gtest/gtest.h"

namespace dog::testing {
namespace {

float Distance(const Grid& g, int r, int c) {
  return std::sqrt(MahalanobisSquared(g.at(Channel::kVelX, r, c), g.at(Channel::kVelY, r, c),
                                      g.at(Channel::kVarVx, r, c), g.at(Channel::kVarVy, r, c),
                                      g.at(Channel::kCovVxy, r, c)));
}

float BetP(const Grid& g, int r, int c) {
  return PignisticOccupancy(g.at(Channel::kOccMass, r, c), g.at(Channel::kFreeMass, r, c));
}

// The classification the builder promises (the Nuss rule with default thresholds).
CellLabel Classify(const Grid& g, int r, int c) {
  if (BetP(g, r, c) < kDefaultOccupancyThreshold) return CellLabel::kFreeOrUnknown;
  return Distance(g, r, c) >= 3.0f ? CellLabel::kDynamic : CellLabel::kStatic;
}

TEST(GridBuilder, ProfilesHaveTheirStatistics) {
  GridBuilder builder(20, 30, 0.2f);
  builder.Free()
      .AddMovingBox(2, 3, 4, 5, 6.0f, -1.0f)
      .AddStaticBox(10, 3, 3, 3)
      .AddClutter(10, 20, 3, 4, 4.0f, 3.0f)
      .AddUnknown(16, 0, 4, 30);
  const Grid g = builder.Build();
  EXPECT_EQ(g.geometry().cell_size_m, 0.2f);
  // Free background.
  EXPECT_EQ(g.at(Channel::kFreeMass, 0, 0), kFreeMass);
  EXPECT_EQ(g.at(Channel::kOccMass, 0, 0), 0.0f);
  // Moving box: exact profile, large distance.
  EXPECT_EQ(g.at(Channel::kOccMass, 3, 4), kObjectOccMass);
  EXPECT_EQ(g.at(Channel::kVelX, 3, 4), 6.0f);
  EXPECT_EQ(g.at(Channel::kVelY, 5, 7), -1.0f);
  EXPECT_EQ(g.at(Channel::kVarVx, 2, 3), kMovingVariance);
  EXPECT_GT(Distance(g, 2, 3), 10.0f);
  EXPECT_EQ(g.at(Channel::kVelX, 2, 8), 0.0f);  // just outside
  // Static: occupied, tiny distance. Clutter: large velocity, small distance.
  EXPECT_LT(Distance(g, 11, 4), 0.5f);
  EXPECT_GT(std::hypot(g.at(Channel::kVelX, 11, 21), g.at(Channel::kVelY, 11, 21)), 4.0f);
  EXPECT_LT(Distance(g, 11, 21), 3.0f);
  // Unknown: BetP 0.5.
  EXPECT_EQ(BetP(g, 18, 10), 0.5f);
  // Labels agree with the statistics everywhere.
  for (int r = 0; r < g.rows(); ++r) {
    for (int c = 0; c < g.cols(); ++c) {
      ASSERT_EQ(static_cast<uint8_t>(Classify(g, r, c)),
                builder.labels()[static_cast<std::size_t>(r) * g.cols() + c])
          << r << "," << c;
    }
  }
  EXPECT_EQ(builder.boxes().size(), 4u);
  ASSERT_EQ(builder.moving_boxes().size(), 1u);
  EXPECT_EQ(builder.moving_boxes()[0].row0, 2);
  EXPECT_TRUE(builder.boxes()[2].clutter);
}

TEST(GridBuilder, BoxesAreClippedToTheGrid) {
  GridBuilder builder(5, 5);
  builder.AddStaticBox(-2, 3, 4, 100);
  const Grid g = builder.Build();
  EXPECT_EQ(g.at(Channel::kOccMass, 0, 3), kObjectOccMass);
  EXPECT_EQ(g.at(Channel::kOccMass, 1, 4), kObjectOccMass);
  EXPECT_EQ(g.at(Channel::kOccMass, 2, 3), 0.0f);
  EXPECT_EQ(g.at(Channel::kOccMass, 0, 2), 0.0f);
  builder.AddMovingBox(100, 100, 3, 3, 5.0f, 0.0f);  // wholly outside: no effect
  EXPECT_EQ(builder.Build().plane(Channel::kVelX)[24], 0.0f);
}

TEST(GridBuilder, MetadataIsCopied) {
  const Grid g = GridBuilder(3, 4).Origin(-1.5, 2.5).Frame(123, 7, "sim").Ego(1, 2, 0.5).Build();
  EXPECT_EQ(g.geometry().origin_x_m, -1.5);
  EXPECT_EQ(g.geometry().origin_y_m, 2.5);
  EXPECT_EQ(g.timestamp_us, 123);
  EXPECT_EQ(g.frame_index, 7u);
  EXPECT_EQ(g.source_id, "sim");
  EXPECT_EQ(g.ego.yaw_rad, 0.5);
}

TEST(GridBuilder, NoiseIsDeterministicAndKeepsClasses) {
  auto make = [](uint64_t seed) {
    GridBuilder b(40, 40);
    b.Free().AddMovingBox(5, 5, 10, 10, 4.0f, 4.0f).AddStaticBox(20, 20, 5, 5).Noise(seed);
    return b;
  };
  const GridBuilder b = make(42);
  const Grid g1 = b.Build();
  const Grid g2 = make(42).Build();
  const Grid g3 = make(43).Build();
  bool differs_from_other_seed = false;
  bool differs_from_clean = false;
  const Grid clean = [&] {
    GridBuilder c(40, 40);
    c.Free().AddMovingBox(5, 5, 10, 10, 4.0f, 4.0f).AddStaticBox(20, 20, 5, 5);
    return c.Build();
  }();
  for (int ch = 0; ch < kNumChannels; ++ch) {
    const auto p1 = g1.plane(static_cast<Channel>(ch));
    const auto p2 = g2.plane(static_cast<Channel>(ch));
    ASSERT_EQ(std::memcmp(p1.data(), p2.data(), p1.size_bytes()), 0) << ch;
    differs_from_other_seed |=
        std::memcmp(p1.data(), g3.plane(static_cast<Channel>(ch)).data(), p1.size_bytes()) != 0;
    differs_from_clean |=
        std::memcmp(p1.data(), clean.plane(static_cast<Channel>(ch)).data(), p1.size_bytes()) != 0;
  }
  EXPECT_TRUE(differs_from_other_seed);
  EXPECT_TRUE(differs_from_clean);
  EXPECT_TRUE(
      ValidateGrid(g1, ValidationOptions{.mass_tolerance = 0, .variance_tolerance = 0}).ok());
  for (int r = 0; r < 40; ++r) {
    for (int c = 0; c < 40; ++c) {
      ASSERT_EQ(static_cast<uint8_t>(Classify(g1, r, c)), b.labels()[r * 40 + c]);
    }
  }
}

TEST(GridBuilderDeathTest, RejectsContradictoryProfiles) {
  EXPECT_DEATH(GridBuilder(0, 5), "rows");
  EXPECT_DEATH(GridBuilder(5, 5).AddMovingBox(0, 0, 2, 2, 0.1f, 0.0f, 1.0f), "distance < 3");
  EXPECT_DEATH(GridBuilder(5, 5).AddClutter(0, 0, 2, 2, 10.0f, 0.0f, 1.0f), "distance >= 3");
  EXPECT_DEATH(GridBuilder(5, 5).AddStaticBox(0, 0, 2, 2, 1.5f), "occ_mass");
  EXPECT_DEATH(GridBuilder(5, 5).AddBox(0, 0, 1, 1, CellValues{.occ_mass = 0.7f, .free_mass = 0.7f},
                                        CellLabel::kStatic),
               "not a valid DOG cell");
}

class DemoSceneTest : public ::testing::TestWithParam<std::pair<int, int>> {};

TEST_P(DemoSceneTest, ContainsEveryKindOfCellAndValidates) {
  const auto [rows, cols] = GetParam();
  for (uint64_t seed : {1u, 2u, 99u}) {
    const GridBuilder scene = MakeDemoScene(rows, cols, seed);
    const Grid g = scene.Build();
    ASSERT_TRUE(ValidateGrid(g).ok());
    ASSERT_EQ(scene.moving_boxes().size(), 3u);
    int counts[3] = {0, 0, 0};
    int agree = 0;
    for (int r = 0; r < rows; ++r) {
      for (int c = 0; c < cols; ++c) {
        const uint8_t label = scene.labels()[static_cast<std::size_t>(r) * cols + c];
        ++counts[label];
        agree += static_cast<uint8_t>(Classify(g, r, c)) == label;
      }
    }
    EXPECT_GT(counts[0], 0);
    EXPECT_GT(counts[1], 0);
    EXPECT_GT(counts[2], 0);
    EXPECT_EQ(agree, rows * cols) << "seed " << seed;
    const Grid again = MakeDemoGrid(rows, cols, seed);
    EXPECT_EQ(std::memcmp(again.plane(Channel::kVelX).data(), g.plane(Channel::kVelX).data(),
                          g.plane(Channel::kVelX).size_bytes()),
              0);
  }
}

INSTANTIATE_TEST_SUITE_P(Sizes, DemoSceneTest,
                         ::testing::Values(std::pair{32, 32}, std::pair{64, 100},
                                           std::pair{600, 600}));

TEST(DemoScene, MovingBoxesDoNotOverlap) {
  for (uint64_t seed = 0; seed < 20; ++seed) {
    const auto boxes = MakeDemoScene(32, 32, seed).boxes();
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      for (std::size_t j = i + 1; j < boxes.size(); ++j) {
        const BoxSpec& a = boxes[i];
        const BoxSpec& b = boxes[j];
        if (a.label == CellLabel::kFreeOrUnknown || b.label == CellLabel::kFreeOrUnknown) continue;
        const bool overlap = a.row0 < b.row0 + b.rows && b.row0 < a.row0 + a.rows &&
                             a.col0 < b.col0 + b.cols && b.col0 < a.col0 + a.cols;
        EXPECT_FALSE(overlap) << "seed " << seed << " boxes " << i << ", " << j;
      }
    }
  }
}

}  // namespace
}  // namespace dog::testing
