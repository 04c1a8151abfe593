#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <string>

#include "client/dogctl/dog_render.h"
#include "gtest/gtest.h"
#include "opencv2/imgcodecs.hpp"

namespace dog::render {
namespace {

// Independent HSV -> 8-bit BGR (H degrees, S and V in [0, 1]), the textbook sextant formula.
cv::Vec3b ExpectedHsv(double h, double s, double v) {
  const double c = v * s;
  const double hp = std::fmod(h, 360.0) / 60.0;
  const double x = c * (1 - std::abs(std::fmod(hp, 2.0) - 1));
  std::array<double, 3> rgb{};
  switch (static_cast<int>(hp)) {
    case 0:
      rgb = {c, x, 0};
      break;
    case 1:
      rgb = {x, c, 0};
      break;
    case 2:
      rgb = {0, c, x};
      break;
    case 3:
      rgb = {0, x, c};
      break;
    case 4:
      rgb = {x, 0, c};
      break;
    default:
      rgb = {c, 0, x};
      break;
  }
  const double m = v - c;
  auto byte = [](double f) { return static_cast<uint8_t>(std::lround(f * 255.0)); };
  return {byte(rgb[2] + m), byte(rgb[1] + m), byte(rgb[0] + m)};
}

cv::Vec3b Grey(int g) {
  return {static_cast<uint8_t>(g), static_cast<uint8_t>(g), static_cast<uint8_t>(g)};
}

void ExpectNear(const cv::Vec3b& got, const cv::Vec3b& want, const std::string& what) {
  for (int ch = 0; ch < 3; ++ch) {
    EXPECT_LE(std::abs(got[ch] - want[ch]), 1)
        << what << ": channel " << ch << " got " << static_cast<int>(got[ch]) << " want "
        << static_cast<int>(want[ch]);
  }
}

struct CellSpec {
  float occ, free, vx, vy;
  cv::Vec3b expected;
  const char* what;
};

// A 2 x 5 grid with one cell per case of the colour coding (default options: threshold 0.7,
// speeds 0.5 .. 10 m/s).
std::vector<CellSpec> Cases() {
  const double kInvSqrt2 = 1.0 / std::numbers::sqrt2;
  return {
      {0.0f, 1.0f, 0, 0, Grey(255), "free"},
      {0.0f, 0.0f, 0, 0, Grey(128), "unknown (BetP 0.5)"},
      {1.0f, 0.0f, 0.2f, 0, Grey(0), "occupied, slower than min speed"},
      {0.3f, 0.2f, 5.0f, 0, Grey(115), "not occupied (BetP 0.55) but moving: grey"},
      {1.0f, 0.0f, 10.0f, 0, ExpectedHsv(0, 1, 1), "+x at full speed: red"},
      {1.0f, 0.0f, 0, 12.0f, ExpectedHsv(90, 1, 1), "+y above full speed: hue 90"},
      {0.9f, 0.0f, -10.0f, 0, ExpectedHsv(180, 1, 1), "-x: cyan"},
      {0.9f, 0.05f, 0, -10.0f, ExpectedHsv(270, 1, 1), "-y: violet"},
      {1.0f, 0.0f, static_cast<float>(-5.25 * kInvSqrt2), static_cast<float>(-5.25 * kInvSqrt2),
       ExpectedHsv(225, 0.4 + 0.6 * 0.5, 0.7 + 0.3 * 0.5), "-x-y at half strength"},
      {1.0f, 0.0f, 0.5f, 0, ExpectedHsv(0, 0.4, 0.7), "+x at exactly min speed"},
  };
}

Grid MakeGrid(const std::vector<CellSpec>& cases, int rows, int cols) {
  auto grid = Grid::Create({.rows = rows, .cols = cols, .cell_size_m = 0.5f});
  EXPECT_TRUE(grid.ok());
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const int r = static_cast<int>(i) / cols, c = static_cast<int>(i) % cols;
    grid->at(Channel::kOccMass, r, c) = cases[i].occ;
    grid->at(Channel::kFreeMass, r, c) = cases[i].free;
    grid->at(Channel::kVelX, r, c) = cases[i].vx;
    grid->at(Channel::kVelY, r, c) = cases[i].vy;
  }
  return *std::move(grid);
}

TEST(RenderTest, CellColoursFollowTheCoding) {
  const RenderOptions options;
  for (const CellSpec& c : Cases()) {
    ExpectNear(CellColour(c.occ, c.free, c.vx, c.vy, options), c.expected, c.what);
  }
}

TEST(RenderTest, ImageSizeAndPixelBlocks) {
  const auto cases = Cases();
  const int rows = 2, cols = 5, scale = 3;
  const Grid grid = MakeGrid(cases, rows, cols);
  RenderOptions options;
  options.scale = scale;
  auto image = RenderDog(grid, options);
  ASSERT_TRUE(image.ok()) << image.status();
  EXPECT_EQ(image->cols, cols * scale);
  EXPECT_EQ(image->rows, rows * scale);
  EXPECT_EQ(image->type(), CV_8UC3);
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const int r = static_cast<int>(i) / cols, c = static_cast<int>(i) % cols;
    for (int dy = 0; dy < scale; ++dy) {
      for (int dx = 0; dx < scale; ++dx) {
        ExpectNear(image->at<cv::Vec3b>(r * scale + dy, c * scale + dx), cases[i].expected,
                   cases[i].what);
      }
    }
  }
}

TEST(RenderTest, PngRoundTrip) {
  const auto cases = Cases();
  const Grid grid = MakeGrid(cases, 2, 5);
  auto image = RenderDog(grid, RenderOptions{.scale = 4});
  ASSERT_TRUE(image.ok());
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("dog_render_test_" + std::to_string(::getpid()) + ".png"))
                               .string();
  ASSERT_TRUE(WritePng(*image, path).ok());
  const cv::Mat back = cv::imread(path, cv::IMREAD_COLOR);
  std::filesystem::remove(path);
  ASSERT_FALSE(back.empty());
  EXPECT_EQ(back.cols, 20);
  EXPECT_EQ(back.rows, 8);
  EXPECT_EQ(cv::norm(back, *image, cv::NORM_INF), 0.0) << "PNG is lossless";
  EXPECT_FALSE(WritePng(*image, "/nonexistent-dir/x.png").ok());
}

TEST(RenderTest, LegendWheelShowsDirections) {
  auto grid = Grid::Create({.rows = 100, .cols = 100, .cell_size_m = 0.15f});
  ASSERT_TRUE(grid.ok());  // all unknown: mid grey
  auto image = RenderDog(*grid, RenderOptions{.scale = 2});
  ASSERT_TRUE(image.ok());
  // 200 x 200 px: radius min(48, 25) = 25, margin 6 -> centre (200 - 6 - 25, 6 + 25).
  const int cx = 169, cy = 31;
  ExpectNear(image->at<cv::Vec3b>(cy, cx + 15), ExpectedHsv(0, 1, 1), "wheel +x");
  ExpectNear(image->at<cv::Vec3b>(cy - 15, cx), ExpectedHsv(90, 1, 1), "wheel +y (up)");
  ExpectNear(image->at<cv::Vec3b>(cy, cx - 15), ExpectedHsv(180, 1, 1), "wheel -x");
  ExpectNear(image->at<cv::Vec3b>(cy + 15, cx), ExpectedHsv(270, 1, 1), "wheel -y (down)");
  ExpectNear(image->at<cv::Vec3b>(150, 50), Grey(128), "away from the legend");
  auto plain = RenderDog(*grid, RenderOptions{.scale = 2, .legend = false});
  ASSERT_TRUE(plain.ok());
  ExpectNear(plain->at<cv::Vec3b>(cy, cx + 15), Grey(128), "no legend");
}

TEST(RenderTest, OverlayOutlinesDynamicCellsAndDrawsPolygons) {
  auto grid = Grid::Create({.rows = 10, .cols = 10, .cell_size_m = 1.0f});
  ASSERT_TRUE(grid.ok());
  RenderOverlay overlay;
  overlay.dynamic_cells.assign(100, 0);
  for (int r = 2; r < 5; ++r) {
    for (int c = 2; c < 5; ++c) overlay.dynamic_cells[r * 10 + c] = 2;
  }
  // A square around cells (7..8, 7..8): world x 7..9, y -7..-9 (origin 0, 0: y = -row).
  overlay.polygons.push_back({{7.0, -7.0}, {9.0, -7.0}, {9.0, -9.0}, {7.0, -9.0}});
  auto image = RenderDog(*grid, RenderOptions{.scale = 4, .legend = false}, overlay);
  ASSERT_TRUE(image.ok());
  const cv::Vec3b magenta(255, 0, 255);
  // Cells 2..4 cover pixels 8..19; the outline runs on pixels 7 and 20.
  EXPECT_EQ(image->at<cv::Vec3b>(7, 7), magenta) << "outline at the block's corner";
  EXPECT_EQ(image->at<cv::Vec3b>(7, 14), magenta) << "outline along the top edge";
  EXPECT_EQ(image->at<cv::Vec3b>(14, 20), magenta) << "outline along the right edge";
  ExpectNear(image->at<cv::Vec3b>(8, 8), Grey(128), "the region's own pixels stay coded");
  ExpectNear(image->at<cv::Vec3b>(14, 14), Grey(128), "inside the region stays coded");
  ExpectNear(image->at<cv::Vec3b>(6, 6), Grey(128), "outline is one pixel wide");
  // The polygon's top edge runs along pixel row 28 from x 28 to 36.
  const cv::Vec3b edge = image->at<cv::Vec3b>(28, 32);
  EXPECT_GT(edge[2], 200) << "red polyline";
  EXPECT_LT(edge[1], 100);
  ExpectNear(image->at<cv::Vec3b>(32, 32), Grey(128), "inside the polygon untouched");

  overlay.dynamic_cells.resize(99);
  EXPECT_EQ(RenderDog(*grid, RenderOptions{}, overlay).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(RenderTest, RejectsBadOptions) {
  auto grid = Grid::Create({.rows = 2, .cols = 2});
  ASSERT_TRUE(grid.ok());
  EXPECT_FALSE(RenderDog(*grid, RenderOptions{.scale = 0}).ok());
  EXPECT_FALSE(RenderDog(*grid, RenderOptions{.scale = 33}).ok());
  EXPECT_FALSE(RenderDog(*grid, RenderOptions{.min_speed_mps = 3, .full_speed_mps = 2}).ok());
  EXPECT_FALSE(RenderDog(*grid, RenderOptions{.occupancy_threshold = NAN}).ok());
}

}  // namespace
}  // namespace dog::render
