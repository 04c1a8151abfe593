#include "core/engine/frame_path.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "core/grid/derived.h"
#include "gtest/gtest.h"
#include "tests/util/grid_builder.h"

namespace dog::engine {
namespace {

ModelDescription Desc(int rows, int cols) {
  ModelDescription d;
  d.rows = rows;
  d.cols = cols;
  d.stride = 4;
  d.classes = {"static", "dynamic"};
  d.dynamic_class = 1;
  d.decision_threshold = 0.6f;
  d.encoding = InputEncoding{1, 10.0f, true};
  return d;
}

TEST(FramePathTest, DecodeAngleMatchesAtan2EverywhereOnTheCircle) {
  // Every direction at 1e-5 rad steps around the circle, at radii from tiny to large, plus the
  // axes and signed zeros; (-pi, pi] with atan2's -pi reported as pi.
  constexpr double kPi = std::numbers::pi;
  double worst = 0;
  std::vector<float> s, c;
  for (int i = 0; i < 628'319; ++i) {
    const double a = -kPi + 1e-5 * i;
    for (double radius : {1e-3, 0.7, 1.0, 37.0}) {
      s.push_back(static_cast<float>(radius * std::sin(a)));
      c.push_back(static_cast<float>(radius * std::cos(a)));
    }
  }
  for (float z : {0.0f, -0.0f, 1.0f, -1.0f, 1e-30f, -1e-30f}) {
    for (float w : {0.0f, -0.0f, 1.0f, -1.0f, 1e-30f, -1e-30f}) {
      s.push_back(z);
      c.push_back(w);
    }
  }
  std::vector<float> out(s.size());
  DecodeAngles(s, c, out);
  for (std::size_t i = 0; i < s.size(); ++i) {
    double exact = std::atan2(static_cast<double>(s[i]), static_cast<double>(c[i]));
    if (exact <= -kPi + 1e-7) exact = kPi;  // -pi and angles rounding to it in float
    // The vector clones contract multiply-adds (FMA) where the scalar build may not.
    ASSERT_NEAR(out[i], DecodeAngle(s[i], c[i]), 5e-7) << "s " << s[i] << " c " << c[i];
    ASSERT_GT(out[i], -std::numbers::pi_v<float>) << "s " << s[i] << " c " << c[i];
    ASSERT_LE(out[i], std::numbers::pi_v<float>) << "s " << s[i] << " c " << c[i];
    double diff = std::fabs(out[i] - exact);
    diff = std::min(diff, 2 * kPi - diff);
    if (s[i] == 0 && c[i] == 0) continue;  // atan2(+-0, +-0): any angle is as good
    worst = std::max(worst, diff);
  }
  EXPECT_LT(worst, 4e-7);
  EXPECT_EQ(DecodeAngle(0.0f, -1.0f), std::numbers::pi_v<float>);
  EXPECT_EQ(DecodeAngle(-0.0f, -1.0f), std::numbers::pi_v<float>);
  EXPECT_EQ(DecodeAngle(0.0f, 1.0f), 0.0f);
  EXPECT_FLOAT_EQ(DecodeAngle(1.0f, 0.0f), std::numbers::pi_v<float> / 2);
  EXPECT_FLOAT_EQ(DecodeAngle(-1.0f, 0.0f), -std::numbers::pi_v<float> / 2);
}

TEST(FramePathTest, PaddingIsTheEncodingOfAnEmptyCell) {
  const auto pad = PaddingValue(InputEncoding{1, 10.0f, false});
  EXPECT_FLOAT_EQ(pad[0], 0.5f);  // BetP of m(O) = m(F) = 0
  EXPECT_FLOAT_EQ(pad[1], 0.5f);  // v = 0 maps to the middle of [-t, t]
  EXPECT_FLOAT_EQ(pad[2], 0.5f);
}

TEST(FramePathTest, EncodePaddedPlacesTheGridTopLeft) {
  Grid g = *Grid::Create(GridGeometry{3, 5, 0.15f, 0, 0});
  g.at(Channel::kOccMass, 2, 4) = 1.0f;
  g.at(Channel::kVelX, 0, 1) = 10.0f;
  const InputEncoding enc{1, 10.0f, false};
  std::vector<float> out(3 * 4 * 8);
  ASSERT_TRUE(EncodePadded(g, enc, 4, 8, out).ok());
  std::vector<float> direct(3 * 15);
  ASSERT_TRUE(EncodeInput(g, enc, direct).ok());
  const auto pad = PaddingValue(enc);
  for (int ch = 0; ch < 3; ++ch) {
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 8; ++c) {
        const float v = out[(ch * 4 + r) * 8 + c];
        if (r < 3 && c < 5) {
          EXPECT_EQ(v, direct[ch * 15 + r * 5 + c]) << ch << " " << r << " " << c;
        } else {
          EXPECT_EQ(v, pad[ch]);
        }
      }
    }
  }
  EXPECT_EQ(out[(0 * 4 + 2) * 8 + 4], 1.0f);
  EXPECT_EQ(out[(1 * 4 + 0) * 8 + 1], 1.0f);
  EXPECT_FALSE(EncodePadded(g, enc, 2, 8, out).ok());
}

// Several row blocks (the encode is spread over threads by blocks of rows) and padding on both
// sides: every cell is the direct encoding or the padding value, nothing left unwritten.
TEST(FramePathTest, EncodePaddedOfALargerGridMatchesTheDirectEncoding) {
  const Grid g = dog::testing::MakeDemoGrid(37, 50, 4);
  const InputEncoding enc{2, 20.0f, true};
  constexpr int kRows = 64, kCols = 56;
  std::vector<float> out(3 * kRows * kCols, std::nanf(""));
  ASSERT_TRUE(EncodePadded(g, enc, kRows, kCols, out).ok());
  std::vector<float> direct(3 * g.cell_count());
  ASSERT_TRUE(EncodeInput(g, enc, direct).ok());
  const auto pad = PaddingValue(enc);
  for (int ch = 0; ch < 3; ++ch) {
    for (int r = 0; r < kRows; ++r) {
      for (int c = 0; c < kCols; ++c) {
        const float want = r < 37 && c < 50 ? direct[(ch * 37 + r) * 50 + c] : pad[ch];
        ASSERT_EQ(out[(ch * kRows + r) * kCols + c], want) << ch << " " << r << " " << c;
      }
    }
  }
}

TEST(FramePathTest, RefinesWithOccupancyAndDecodesAngles) {
  const int rows = 2, cols = 3, h = 4, w = 4;
  Grid g = *Grid::Create(GridGeometry{rows, cols, 0.15f, 0, 0});
  // Column 0 occupied (BetP 0.9), column 1 at exactly the threshold (0.7), column 2 free.
  for (int r = 0; r < rows; ++r) {
    g.at(Channel::kOccMass, r, 0) = 0.9f;
    g.at(Channel::kOccMass, r, 1) = 0.4f;  // BetP = 0.4 + 0.3 = 0.7
    g.at(Channel::kFreeMass, r, 1) = 0.0f;
    g.at(Channel::kFreeMass, r, 2) = 0.9f;
  }
  g.at(Channel::kOccMass, 0, 1) = 0.4f;
  ASSERT_GE(PignisticOccupancy(0.4f, 0.0f), kDefaultOccupancyThreshold);
  std::vector<float> scores(2 * h * w), s(h * w), c(h * w);
  const float p_dyn[rows][cols] = {{0.9f, 0.9f, 0.9f}, {0.1f, 0.6f, 0.1f}};
  for (int r = 0; r < rows; ++r) {
    for (int k = 0; k < cols; ++k) {
      scores[h * w + r * w + k] = p_dyn[r][k];
      scores[r * w + k] = 1.0f - p_dyn[r][k];
      s[r * w + k] = std::sin(0.5f * (r * cols + k) - 1.0f);
      c[r * w + k] = std::cos(0.5f * (r * cols + k) - 1.0f);
    }
  }
  s[0] = 0.0f;
  c[0] = -1.0f;  // exactly pi
  NetworkPlanes planes{scores, 2, true, s, c, h, w};
  FrameResult result;
  Postprocess(planes, g, Desc(rows, cols), FrameOptions{}, result);
  ASSERT_EQ(result.labels.size(), 6u);
  EXPECT_EQ(result.labels[0], CellLabel::kDynamic);
  EXPECT_EQ(result.labels[1], CellLabel::kDynamic);
  EXPECT_EQ(result.labels[2], CellLabel::kFreeOrUnknown);  // dynamic by the CNN, but free
  EXPECT_EQ(result.labels[3], CellLabel::kStatic);
  EXPECT_EQ(result.labels[4], CellLabel::kDynamic);  // 0.6 >= decision threshold 0.6
  EXPECT_EQ(result.labels[5], CellLabel::kFreeOrUnknown);
  EXPECT_FLOAT_EQ(result.dynamic_probability[4], 0.6f);
  EXPECT_FLOAT_EQ(result.orientation[0], std::numbers::pi_v<float>);
  for (int i = 1; i < 6; ++i) EXPECT_NEAR(result.orientation[i], 0.5f * i - 1.0f, 1e-6f);

  // Logits give the same probabilities through the softmax.
  std::vector<float> logits(scores.size());
  for (std::size_t i = 0; i < logits.size(); ++i) logits[i] = std::log(std::max(scores[i], 1e-30f));
  NetworkPlanes from_logits{logits, 2, false, {}, {}, h, w};
  FrameResult again;
  FrameOptions stricter;
  stricter.decision_threshold = 0.95f;
  Postprocess(from_logits, g, Desc(rows, cols), stricter, again);
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(again.dynamic_probability[i], result.dynamic_probability[i], 1e-6f);
  }
  EXPECT_EQ(again.labels[0], CellLabel::kStatic);  // 0.9 < 0.95
  EXPECT_TRUE(again.orientation.empty());
}

}  // namespace
}  // namespace dog::engine
