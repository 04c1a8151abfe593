#include "core/grid/encoding.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/util/grid_builder.h"

namespace dog {
namespace {

using ::testing::HasSubstr;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

struct Cell {
  float occ, free, vx, vy, var_vx, var_vy, cov;
};

// occ 0.6, free 0.1 -> BetP 0.75; v = (3, -4.4); Sigma = [[4, 0.5], [0.5, 1]].
constexpr Cell kCell = {0.6f, 0.1f, 3.0f, -4.4f, 4.0f, 1.0f, 0.5f};

std::vector<float> Encode(const Cell& c, int combination, float t, bool discretize) {
  std::vector<float> out(kEncodedChannels, -1.0f);
  EncodeCell(c.occ, c.free, c.vx, c.vy, c.var_vx, c.var_vy, c.cov,
             InputEncoding{.combination = combination, .range_t = t, .discretize_8bit = discretize},
             out.data());
  return out;
}

// Expected values below come from exact arithmetic (t = 10): x -> (x + 10) / 20.
TEST(EncodeCell, Combination1VelocitiesXY) {
  const auto out = Encode(kCell, 1, 10.0f, false);
  EXPECT_NEAR(out[0], 0.75f, 1e-6f);
  EXPECT_NEAR(out[1], 0.65f, 1e-6f);  // vx = 3
  EXPECT_NEAR(out[2], 0.28f, 1e-6f);  // vy = -4.4
}

TEST(EncodeCell, Combination2NormalizedVelocities) {
  const auto out = Encode(kCell, 2, 10.0f, false);
  EXPECT_NEAR(out[0], 0.75f, 1e-6f);
  EXPECT_NEAR(out[1], 0.575f, 1e-6f);  // 3 / sqrt(4) = 1.5
  EXPECT_NEAR(out[2], 0.28f, 1e-6f);   // -4.4 / sqrt(1)
}

TEST(EncodeCell, Combination3OccupancyWithoutFreeSpace) {
  const auto out = Encode(kCell, 3, 10.0f, false);
  EXPECT_NEAR(out[0], 0.8f, 1e-6f);  // 0.5 + 0.6 / 2, m(F) ignored
  EXPECT_NEAR(out[1], 0.575f, 1e-6f);
  EXPECT_NEAR(out[2], 0.28f, 1e-6f);
  Cell no_free = kCell;
  no_free.free = 0.4f;
  EXPECT_EQ(Encode(no_free, 3, 10.0f, false)[0], out[0]);
  EXPECT_NEAR(Encode(Cell{0, 0.9f, 0, 0, 0, 0, 0}, 3, 10.0f, false)[0], 0.5f, 1e-7f);
}

TEST(EncodeCell, Combination4OverallVelocityAndVariance) {
  const auto out = Encode(kCell, 4, 10.0f, false);
  EXPECT_NEAR(out[0], 0.75f, 1e-6f);
  EXPECT_NEAR(out[1], 0.7662705395f, 1e-6f);  // |v| = sqrt(9 + 19.36)
  EXPECT_NEAR(out[2], 0.8f, 1e-6f);           // Var_overall = 4 + 2 * 0.5 + 1 = 6
}

TEST(EncodeCell, Combination5OverallVelocityAndMahalanobis) {
  const auto out = Encode(kCell, 5, 10.0f, false);
  EXPECT_NEAR(out[0], 0.75f, 1e-6f);
  EXPECT_NEAR(out[1], 0.7662705395f, 1e-6f);
  EXPECT_NEAR(out[2], 0.7577337133f, 1e-6f);  // m = sqrt(99.64 / 3.75)
}

TEST(EncodeCell, EightBitDiscretisation) {
  // k = round(255 x), none of these near a tie (see the exact values above).
  EXPECT_EQ(Encode(kCell, 1, 10.0f, true),
            (std::vector<float>{191 / 255.0f, 166 / 255.0f, 71 / 255.0f}));
  EXPECT_EQ(Encode(kCell, 2, 10.0f, true),
            (std::vector<float>{191 / 255.0f, 147 / 255.0f, 71 / 255.0f}));
  EXPECT_EQ(Encode(kCell, 3, 10.0f, true),
            (std::vector<float>{204 / 255.0f, 147 / 255.0f, 71 / 255.0f}));
  EXPECT_EQ(Encode(kCell, 4, 10.0f, true),
            (std::vector<float>{191 / 255.0f, 195 / 255.0f, 204 / 255.0f}));
  EXPECT_EQ(Encode(kCell, 5, 10.0f, true),
            (std::vector<float>{191 / 255.0f, 195 / 255.0f, 193 / 255.0f}));
  // Every 8-bit output is exactly some k / 255.
  for (int comb = 1; comb <= 5; ++comb) {
    for (float v : Encode(kCell, comb, 5.0f, true)) {
      const float q = v * 255.0f;
      EXPECT_EQ(q, std::round(q)) << comb;
      EXPECT_EQ(v, std::round(q) / 255.0f);
    }
  }
}

TEST(EncodeCell, EightBitRoundsHalfToEven) {
  // t = 127.5 makes 2t = 255, so 255 * (v + t) / (2t) = v + 127.5 exactly for these v.
  const auto at = [](float vx) { return Encode(Cell{0, 0, vx, 0, 0, 0, 0}, 1, 127.5f, true)[1]; };
  EXPECT_EQ(at(-1.0f), 126 / 255.0f);  // 126.5 -> 126
  EXPECT_EQ(at(1.0f), 128 / 255.0f);   // 128.5 -> 128
  EXPECT_EQ(at(2.0f), 130 / 255.0f);   // 129.5 -> 130
  EXPECT_EQ(at(-125.0f), 2 / 255.0f);  // 2.5 -> 2
}

TEST(EncodeCell, ClipsAtPlusMinusT) {
  for (bool q : {false, true}) {
    const auto hi = Encode(Cell{1, 0, 25.0f, -25.0f, 1, 1, 0}, 1, 10.0f, q);
    EXPECT_EQ(hi[1], 1.0f);
    EXPECT_EQ(hi[2], 0.0f);
    const auto edge = Encode(Cell{1, 0, 10.0f, -10.0f, 1, 1, 0}, 1, 10.0f, q);
    EXPECT_EQ(edge[1], 1.0f);
    EXPECT_EQ(edge[2], 0.0f);
    // Normalised velocity 30 / sqrt(0.01) = 300 clips at t = 5; Mahalanobis likewise.
    const auto norm = Encode(Cell{1, 0, 30.0f, 0, 0.01f, 0.01f, 0}, 2, 5.0f, q);
    EXPECT_EQ(norm[1], 1.0f);
    EXPECT_EQ(norm[2], q ? 128 / 255.0f : 0.5f);  // vy = 0 -> middle
    EXPECT_EQ(Encode(Cell{1, 0, 30.0f, 0, 0.01f, 0.01f, 0}, 5, 5.0f, q)[2], 1.0f);
    // Var_overall can be negative for strong negative covariance (eq. 3.3 as written).
    EXPECT_EQ(Encode(Cell{1, 0, 0, 0, 1, 1, -30.0f}, 4, 5.0f, q)[2], 0.0f);
  }
}

TEST(EncodeCell, ZeroMapsToTheMiddle) {
  const auto out = Encode(Cell{0, 1, 0, 0, 0, 0, 0}, 1, 10.0f, false);
  EXPECT_EQ(out[0], 0.0f);
  EXPECT_EQ(out[1], 0.5f);
  EXPECT_EQ(out[2], 0.5f);
  EXPECT_EQ(Encode(Cell{0, 1, 0, 0, 0, 0, 0}, 1, 10.0f, true)[1], 128 / 255.0f);  // 127.5 -> 128
}

TEST(EncodeCell, OccupancyClampedToUnitRangeWithinMassTolerance) {
  const auto out = Encode(Cell{1.0009f, 0, 0, 0, 0, 0, 0}, 1, 10.0f, false);
  EXPECT_EQ(out[0], 1.0f);
  EXPECT_EQ(Encode(Cell{0, 1.0009f, 0, 0, 0, 0, 0}, 1, 10.0f, false)[0], 0.0f);
}

TEST(EncodeCell, NanGoesToTheLowerBound) {
  const auto out = Encode(Cell{kNaN, 0, kNaN, kNaN, 1, 1, 0}, 1, 10.0f, true);
  EXPECT_EQ(out, (std::vector<float>{0.0f, 0.0f, 0.0f}));
}

TEST(EncodeCell, InvalidEncodingWritesZeros) {
  EXPECT_EQ(Encode(kCell, 0, 10.0f, false), (std::vector<float>{0.0f, 0.0f, 0.0f}));
  EXPECT_EQ(Encode(kCell, 6, 10.0f, false), (std::vector<float>{0.0f, 0.0f, 0.0f}));
}

TEST(CheckEncoding, AcceptsThesisSettings) {
  for (int comb = 1; comb <= 5; ++comb) {
    for (float t : {5.0f, 10.0f, 15.0f, 20.0f, 25.0f}) {
      EXPECT_TRUE(CheckEncoding(InputEncoding{.combination = comb, .range_t = t}).ok());
    }
  }
}

TEST(CheckEncoding, RejectsBadSettings) {
  for (int comb : {0, -1, 6}) {
    const absl::Status status = CheckEncoding(InputEncoding{.combination = comb});
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
    EXPECT_EQ(std::string(status.message()),
              "encoding.combination: expected 1..5, got " + std::to_string(comb));
  }
  for (float t : {0.0f, -5.0f, kNaN, std::numeric_limits<float>::infinity()}) {
    const absl::Status status = CheckEncoding(InputEncoding{.range_t = t});
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << t;
    EXPECT_THAT(std::string(status.message()),
                HasSubstr("encoding.range_t: expected a finite value > 0"));
  }
}

TEST(EncodeInput, PlanarChwMatchesEncodeCell) {
  const Grid grid = testing::MakeDemoGrid(40, 36, 9);
  const std::size_t n = grid.cell_count();
  std::vector<float> out(kEncodedChannels * n);
  for (int comb = 1; comb <= 5; ++comb) {
    for (bool q : {false, true}) {
      const InputEncoding encoding{.combination = comb, .range_t = 10.0f, .discretize_8bit = q};
      ASSERT_TRUE(EncodeInput(grid, encoding, out).ok());
      for (std::size_t i = 0; i < n; ++i) {
        float cell[kEncodedChannels];
        EncodeCell(grid.plane(Channel::kOccMass)[i], grid.plane(Channel::kFreeMass)[i],
                   grid.plane(Channel::kVelX)[i], grid.plane(Channel::kVelY)[i],
                   grid.plane(Channel::kVarVx)[i], grid.plane(Channel::kVarVy)[i],
                   grid.plane(Channel::kCovVxy)[i], encoding, cell);
        for (int ch = 0; ch < kEncodedChannels; ++ch) {
          ASSERT_EQ(out[ch * n + i], cell[ch]) << comb << " " << i << " " << ch;
          ASSERT_GE(cell[ch], 0.0f);
          ASSERT_LE(cell[ch], 1.0f);
        }
      }
    }
  }
}

TEST(EncodeInput, RowsGoToTheirStridedPlaceAndNothingElseIsWritten) {
  const Grid grid = testing::MakeDemoGrid(7, 9, 3);
  const InputEncoding encoding{.combination = 5, .range_t = 15.0f, .discretize_8bit = true};
  std::vector<float> direct(kEncodedChannels * grid.cell_count());
  ASSERT_TRUE(EncodeInput(grid, encoding, direct).ok());
  constexpr std::size_t kRowStride = 12, kPlaneStride = 8 * kRowStride;
  constexpr float kUntouched = -7.0f;
  std::vector<float> out(kEncodedChannels * kPlaneStride, kUntouched);
  ASSERT_TRUE(EncodeInputRows(grid, encoding, 2, 5, kRowStride, kPlaneStride, out).ok());
  for (int ch = 0; ch < kEncodedChannels; ++ch) {
    for (std::size_t r = 0; r < 8; ++r) {
      for (std::size_t c = 0; c < kRowStride; ++c) {
        const float got = out[ch * kPlaneStride + r * kRowStride + c];
        if (r >= 2 && r < 5 && c < 9) {
          ASSERT_EQ(got, direct[ch * grid.cell_count() + r * 9 + c]) << ch << " " << r << " " << c;
        } else {
          ASSERT_EQ(got, kUntouched) << ch << " " << r << " " << c;
        }
      }
    }
  }
  // Rows outside the grid, a stride narrower than a row, an output too small.
  EXPECT_EQ(EncodeInputRows(grid, encoding, 5, 8, kRowStride, kPlaneStride, out).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(EncodeInputRows(grid, encoding, 0, 7, 8, kPlaneStride, out).code(),
            absl::StatusCode::kInvalidArgument);
  std::vector<float> small(2 * kPlaneStride + 4 * kRowStride);
  const absl::Status too_small =
      EncodeInputRows(grid, encoding, 0, 7, kRowStride, kPlaneStride, small);
  EXPECT_EQ(too_small.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(too_small.message()), HasSubstr("expected at least"));
}

TEST(EncodeInput, RejectsBadEncodingAndWrongSize) {
  const Grid grid = *Grid::Create(GridGeometry{.rows = 2, .cols = 3});
  std::vector<float> out(18);
  EXPECT_EQ(EncodeInput(grid, InputEncoding{.combination = 9}, out).code(),
            absl::StatusCode::kInvalidArgument);
  std::vector<float> small(17);
  const absl::Status status = EncodeInput(grid, InputEncoding{}, small);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(std::string(status.message()), "encoded input: expected 18 floats (3 x 2 x 3), got 17");
}

}  // namespace
}  // namespace dog
