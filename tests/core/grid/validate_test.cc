#include "core/grid/validate.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <random>
#include <string>
#include <tuple>

#include "absl/status/status.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dog {
namespace {

using ::testing::HasSubstr;

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

std::string Message(const absl::Status& status) { return std::string(status.message()); }

// A valid grid: free space with a little velocity spread everywhere.
Grid ValidGrid(int rows = 4, int cols = 5) {
  Grid grid = *Grid::Create(GridGeometry{.rows = rows, .cols = cols});
  for (float& v : grid.plane(Channel::kOccMass)) v = 0.3f;
  for (float& v : grid.plane(Channel::kFreeMass)) v = 0.7f;  // sum exactly 1
  for (float& v : grid.plane(Channel::kVelX)) v = -2.0f;
  for (float& v : grid.plane(Channel::kVarVx)) v = 0.5f;
  for (float& v : grid.plane(Channel::kCovVxy)) v = -0.25f;
  return grid;
}

TEST(ValidateGrid, AcceptsValidGrids) {
  EXPECT_TRUE(ValidateGrid(ValidGrid()).ok());
  EXPECT_TRUE(ValidateGrid(*Grid::Create(GridGeometry{.rows = 1, .cols = 1})).ok());
}

class NonFiniteTest : public ::testing::TestWithParam<std::tuple<int, float>> {};

TEST_P(NonFiniteTest, EveryChannelRejectsNanAndInf) {
  const auto [channel_index, bad] = GetParam();
  const Channel channel = static_cast<Channel>(channel_index);
  Grid grid = ValidGrid();
  grid.at(channel, 2, 3) = bad;
  const absl::Status status = ValidateGrid(grid);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  const std::string value = std::isnan(bad) ? "nan" : bad > 0 ? "inf" : "-inf";
  EXPECT_EQ(Message(status), "grid." + std::string(ChannelName(channel)) +
                                 ": cell (row 2, col 3) is " + value + "; expected a finite value");
}

INSTANTIATE_TEST_SUITE_P(AllChannels, NonFiniteTest,
                         ::testing::Combine(::testing::Range(0, kNumChannels),
                                            ::testing::Values(kNaN, kInf, -kInf)));

TEST(ValidateGrid, NamesTheFirstOffendingCellInRowMajorOrder) {
  Grid grid = ValidGrid();
  grid.at(Channel::kVelY, 3, 0) = kNaN;
  grid.at(Channel::kVelY, 1, 4) = kNaN;
  EXPECT_THAT(Message(ValidateGrid(grid)), HasSubstr("grid.vel_y: cell (row 1, col 4) is nan"));
}

TEST(ValidateGrid, FindsOffendersBeyondTheFirstBlock) {
  Grid grid = ValidGrid(100, 100);
  grid.at(Channel::kCovVxy, 99, 99) = kInf;
  EXPECT_THAT(Message(ValidateGrid(grid)), HasSubstr("grid.cov_vxy: cell (row 99, col 99)"));
  grid.at(Channel::kCovVxy, 99, 99) = 0.0f;
  grid.at(Channel::kOccMass, 57, 3) = 2.0f;
  grid.at(Channel::kOccMass, 80, 3) = 3.0f;
  EXPECT_THAT(Message(ValidateGrid(grid)), HasSubstr("grid.occ_mass: cell (row 57, col 3) is 2"));
}

TEST(ValidateGrid, MassesOutOfRange) {
  for (Channel channel : {Channel::kOccMass, Channel::kFreeMass}) {
    for (float bad : {-0.01f, 1.01f, -5.0f, 1e20f}) {
      Grid grid = *Grid::Create(GridGeometry{.rows = 3, .cols = 3});
      grid.at(channel, 1, 2) = bad;
      const absl::Status status = ValidateGrid(grid);
      EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
      EXPECT_THAT(Message(status), HasSubstr("grid." + std::string(ChannelName(channel)) +
                                             ": cell (row 1, col 2) is "));
      EXPECT_THAT(Message(status), HasSubstr("expected a mass in [0, 1] (tolerance 0.001)"));
    }
  }
}

TEST(ValidateGrid, MassToleranceIsInclusiveAndConfigurable) {
  Grid grid = *Grid::Create(GridGeometry{.rows = 2, .cols = 2});
  grid.at(Channel::kOccMass, 0, 0) = 1.0009f;
  grid.at(Channel::kFreeMass, 1, 1) = -0.0009f;
  EXPECT_TRUE(ValidateGrid(grid).ok());
  const absl::Status strict = ValidateGrid(grid, ValidationOptions{.mass_tolerance = 0.0f});
  EXPECT_EQ(Message(strict),
            "grid.occ_mass: cell (row 0, col 0) is 1.0009; expected a mass in [0, 1] "
            "(tolerance 0)");
}

TEST(ValidateGrid, MassSumAboveOne) {
  Grid grid = ValidGrid();
  grid.at(Channel::kOccMass, 3, 1) = 0.6f;
  grid.at(Channel::kFreeMass, 3, 1) = 0.5f;
  const absl::Status status = ValidateGrid(grid);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(Message(status),
            "grid.occ_mass + grid.free_mass: cell (row 3, col 1) sums to 1.1 (0.6 + 0.5); "
            "expected m(O) + m(F) <= 1 (tolerance 0.001)");
  // Within tolerance passes.
  grid.at(Channel::kFreeMass, 3, 1) = 0.4005f;
  EXPECT_TRUE(ValidateGrid(grid).ok());
}

TEST(ValidateGrid, NegativeVariance) {
  for (Channel channel : {Channel::kVarVx, Channel::kVarVy}) {
    Grid grid = ValidGrid();
    grid.at(channel, 0, 4) = -0.5f;
    const absl::Status status = ValidateGrid(grid);
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
    EXPECT_EQ(Message(status), "grid." + std::string(ChannelName(channel)) +
                                   ": cell (row 0, col 4) is -0.5; expected a variance >= 0 "
                                   "(m/s)^2 (tolerance 1e-06)");
    grid.at(channel, 0, 4) = -5e-7f;  // within the default tolerance
    EXPECT_TRUE(ValidateGrid(grid).ok());
  }
}

TEST(ValidateGrid, NegativeCovarianceIsFine) {
  Grid grid = ValidGrid();
  grid.at(Channel::kCovVxy, 1, 1) = -100.0f;
  EXPECT_TRUE(ValidateGrid(grid).ok());
}

TEST(ValidateGrid, FieldPrefix) {
  Grid grid = ValidGrid();
  grid.at(Channel::kVelX, 0, 0) = kNaN;
  EXPECT_THAT(Message(ValidateGrid(grid, {}, "request.grid.")),
              HasSubstr("request.grid.vel_x: cell (row 0, col 0)"));
}

TEST(ValidateGrid, NonFiniteIsReportedBeforeRangeErrors) {
  Grid grid = ValidGrid();
  grid.at(Channel::kOccMass, 0, 0) = 5.0f;
  grid.at(Channel::kVarVy, 3, 4) = kNaN;
  EXPECT_THAT(Message(ValidateGrid(grid)), HasSubstr("grid.var_vy: cell (row 3, col 4) is nan"));
}

// KnownBounds that prove a channel's range skip its per-cell scan; the result must not change.
KnownBounds AllKnown(float lo, float hi) {
  KnownBounds known;
  for (auto& k : known) k = ValueBounds{.lo = lo, .hi = hi};
  return known;
}

TEST(ValidateGridWithKnownBounds, MassSumIsCheckedEvenWhenEveryRangeIsProven) {
  Grid grid = ValidGrid();
  grid.at(Channel::kOccMass, 3, 1) = 0.6f;
  grid.at(Channel::kFreeMass, 3, 1) = 0.5f;
  EXPECT_EQ(Message(ValidateGrid(grid, {}, "grid.", AllKnown(0.0f, 1.0f))),
            Message(ValidateGrid(grid)));
  EXPECT_THAT(Message(ValidateGrid(grid, {}, "grid.", AllKnown(0.0f, 1.0f))),
              HasSubstr("sums to 1.1"));
}

TEST(ValidateGridWithKnownBounds, BoundsThatDoNotProveTheRangeStillScanTheCells) {
  for (Channel channel : {Channel::kVarVx, Channel::kOccMass, Channel::kVelY}) {
    Grid grid = ValidGrid();
    grid.at(channel, 2, 3) = channel == Channel::kVelY ? kInf : -0.5f;
    KnownBounds known;
    // Wider than allowed (masses, variances) or not finite: no proof.
    known[static_cast<int>(channel)] = ValueBounds{.lo = -1.0f, .hi = kInf};
    const absl::Status with = ValidateGrid(grid, {}, "grid.", known);
    EXPECT_EQ(with.code(), absl::StatusCode::kInvalidArgument) << ChannelName(channel);
    EXPECT_EQ(Message(with), Message(ValidateGrid(grid)));
  }
}

TEST(ValidateGridWithKnownBounds, ErrorsKeepTheDocumentedOrder) {
  // The one-pass check finds the range error first, but the message names the non-finite value,
  // as without bounds.
  Grid grid = ValidGrid();
  grid.at(Channel::kOccMass, 0, 0) = 5.0f;
  grid.at(Channel::kVarVy, 3, 4) = kNaN;
  KnownBounds known;
  known[static_cast<int>(Channel::kCovVxy)] = ValueBounds{.lo = -1.0f, .hi = 1.0f};
  EXPECT_THAT(Message(ValidateGrid(grid, {}, "grid.", known)),
              HasSubstr("grid.var_vy: cell (row 3, col 4) is nan"));
  EXPECT_TRUE(ValidateGrid(ValidGrid(), {}, "grid.", known).ok());
}

// CheckUint8MassSum decides and words every grid as ValidateGrid does on the decoded masses. Maps
// of 1/255 per step put many sums right at 1 + tolerance, where a table off by one would differ.
TEST(CheckUint8MassSum, AgreesWithTheCheckOnDecodedPlanes) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const int rows = 24;
  const int cols = 31;
  int rejected = 0;
  for (int trial = 0; trial < 400; ++trial) {
    // Maps within [0, 1]: the masses' range checks pass, only the sum can fail.
    const float occ_offset = trial % 4 == 0 ? 0.0f : 0.2f * unit(rng);
    const float free_offset = trial % 4 == 0 ? 0.0f : 0.2f * unit(rng);
    const float occ_scale =
        trial % 4 == 0 ? 1.0f / 255.0f : (1.0f - occ_offset) / 255.0f * unit(rng);
    const float free_scale =
        trial % 4 == 0 ? 1.0f / 255.0f : (1.0f - free_offset) / 255.0f * unit(rng) + 1e-6f;
    std::string occ_bytes(rows * cols, '\0');
    std::string free_bytes(rows * cols, '\0');
    for (std::size_t i = 0; i < occ_bytes.size(); ++i) {
      const int a = byte(rng);
      occ_bytes[i] = static_cast<char>(a);
      // Mostly complementary bytes (sums near 1), some random.
      const int b = trial % 3 == 0 ? byte(rng) : std::clamp(255 - a + byte(rng) % 3 - 1, 0, 255);
      free_bytes[i] = static_cast<char>(b);
    }
    const WirePlaneView occ{PlaneDtype::kUint8, occ_bytes, occ_scale + 1e-7f, occ_offset};
    const WirePlaneView free_mass{PlaneDtype::kUint8, free_bytes, free_scale, free_offset};
    Grid grid = ValidGrid(rows, cols);
    ASSERT_TRUE(DecodePlane(occ, "occ", grid.plane(Channel::kOccMass)).ok());
    ASSERT_TRUE(DecodePlane(free_mass, "free", grid.plane(Channel::kFreeMass)).ok());
    const absl::Status want = ValidateGrid(grid);
    const absl::Status got = CheckUint8MassSum(occ, free_mass, cols, {}, "grid.");
    ASSERT_EQ(got, want) << "trial " << trial;
    if (!want.ok()) {
      ++rejected;
      EXPECT_THAT(Message(want), HasSubstr("expected m(O) + m(F) <= 1"));
    }
  }
  // Both outcomes were exercised.
  EXPECT_GT(rejected, 50);
  EXPECT_LT(rejected, 350);
}

TEST(ValidateGridWithKnownBounds, MassSumCheckedByTheCallerIsNotRepeated) {
  Grid grid = ValidGrid();
  grid.at(Channel::kOccMass, 1, 1) = 0.9f;
  grid.at(Channel::kFreeMass, 1, 1) = 0.9f;
  EXPECT_FALSE(ValidateGrid(grid, {}, "grid.", KnownBounds{}).ok());
  EXPECT_TRUE(ValidateGrid(grid, {}, "grid.", KnownBounds{}, MassSum::kChecked).ok());
  // The range checks still run.
  grid.at(Channel::kVarVx, 0, 0) = -1.0f;
  EXPECT_FALSE(ValidateGrid(grid, {}, "grid.", KnownBounds{}, MassSum::kChecked).ok());
}

}  // namespace
}  // namespace dog
