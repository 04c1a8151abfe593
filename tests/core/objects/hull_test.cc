#include "core/objects/hull.h"

#include <algorithm>
#include <random>
#include <vector>

#include "gtest/gtest.h"

namespace dog {
namespace {

GridGeometry Geometry() {
  return {.rows = 20, .cols = 30, .cell_size_m = 0.5f, .origin_x_m = -1.5, .origin_y_m = 2.0};
}

std::vector<int> BoxCells(const GridGeometry& g, int r0, int c0, int h, int w) {
  std::vector<int> cells;
  for (int r = r0; r < r0 + h; ++r) {
    for (int c = c0; c < c0 + w; ++c) cells.push_back(r * g.cols + c);
  }
  return cells;
}

double TwiceArea(const std::vector<Point2>& poly) {
  double a = 0.0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Point2& p = poly[i];
    const Point2& q = poly[(i + 1) % poly.size()];
    a += p.x * q.y - q.x * p.y;
  }
  return a;
}

double Cross(const Point2& o, const Point2& a, const Point2& b) {
  return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

void ExpectPoint(const Point2& p, double x, double y) {
  EXPECT_DOUBLE_EQ(p.x, x);
  EXPECT_DOUBLE_EQ(p.y, y);
}

TEST(HullTest, RectangleHullIsItsFourCornerCellCentresCounterClockwise) {
  const GridGeometry g = Geometry();
  // Rows 2..5, cols 3..7. Centres: x = -1.5 + (c + 0.5) * 0.5, y = 2 - (r + 0.5) * 0.5.
  const std::vector<Point2> hull = CellHullWorld(g, BoxCells(g, 2, 3, 4, 5));
  ASSERT_EQ(hull.size(), 4u);
  // Start at the smallest x, then smallest y: the bottom-left corner (row 5, col 3).
  ExpectPoint(hull[0], 0.25, -0.75);  // (r 5, c 3)
  ExpectPoint(hull[1], 2.25, -0.75);  // (r 5, c 7): bottom-right
  ExpectPoint(hull[2], 2.25, 0.75);   // (r 2, c 7): top-right
  ExpectPoint(hull[3], 0.25, 0.75);   // (r 2, c 3): top-left
  EXPECT_GT(TwiceArea(hull), 0.0);    // counter-clockwise in world coordinates
  EXPECT_DOUBLE_EQ(TwiceArea(hull), 2.0 * 2.0 * 1.5);
}

TEST(HullTest, DegenerateSets) {
  const GridGeometry g = Geometry();
  EXPECT_TRUE(CellHullWorld(g, {}).empty());

  const int one[] = {4 * 30 + 6};
  const std::vector<Point2> single = CellHullWorld(g, one);
  ASSERT_EQ(single.size(), 1u);
  ExpectPoint(single[0], g.CellCenterX(6), g.CellCenterY(4));

  const std::vector<Point2> row = CellHullWorld(g, BoxCells(g, 3, 2, 1, 6));
  ASSERT_EQ(row.size(), 2u);
  ExpectPoint(row[0], g.CellCenterX(2), g.CellCenterY(3));
  ExpectPoint(row[1], g.CellCenterX(7), g.CellCenterY(3));

  const int diagonal[] = {1 * 30 + 1, 2 * 30 + 2, 3 * 30 + 3, 4 * 30 + 4};
  const std::vector<Point2> diag = CellHullWorld(g, diagonal);
  ASSERT_EQ(diag.size(), 2u);
  ExpectPoint(diag[0], g.CellCenterX(1), g.CellCenterY(1));
  ExpectPoint(diag[1], g.CellCenterX(4), g.CellCenterY(4));
}

TEST(HullTest, LShapeHullIsATriangle) {
  const GridGeometry g = Geometry();
  std::vector<int> cells = BoxCells(g, 0, 0, 4, 1);              // column 0, rows 0..3
  for (int c = 1; c <= 3; ++c) cells.push_back(3 * g.cols + c);  // row 3, cols 1..3
  std::sort(cells.begin(), cells.end());
  const std::vector<Point2> hull = CellHullWorld(g, cells);
  // Centres (0,0) top, (3,0) bottom-left, (3,3) bottom-right: a triangle.
  ASSERT_EQ(hull.size(), 3u);
  ExpectPoint(hull[0], g.CellCenterX(0), g.CellCenterY(3));
  ExpectPoint(hull[1], g.CellCenterX(3), g.CellCenterY(3));
  ExpectPoint(hull[2], g.CellCenterX(0), g.CellCenterY(0));
}

TEST(HullTest, RandomSetsGiveStrictlyConvexCcwHullsContainingEveryCentre) {
  const GridGeometry g = Geometry();
  std::mt19937 rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<int> cells;
    const int count = 3 + static_cast<int>(rng() % 40);
    for (int i = 0; i < count; ++i) cells.push_back(static_cast<int>(rng() % g.cell_count()));
    std::sort(cells.begin(), cells.end());
    cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
    const std::vector<Point2> hull = CellHullWorld(g, cells);
    if (hull.size() < 3) continue;  // collinear draw
    EXPECT_GT(TwiceArea(hull), 0.0);
    for (std::size_t i = 0; i < hull.size(); ++i) {
      const Point2& a = hull[i];
      const Point2& b = hull[(i + 1) % hull.size()];
      const Point2& c = hull[(i + 2) % hull.size()];
      EXPECT_GT(Cross(a, b, c), 1e-12) << "not strictly convex at vertex " << i;
      for (int cell : cells) {
        const Point2 p{g.CellCenterX(cell % g.cols), g.CellCenterY(cell / g.cols)};
        EXPECT_GE(Cross(a, b, p), -1e-9) << "centre outside the hull";
      }
    }
    for (const Point2& v : hull) {  // every vertex is a cell centre
      EXPECT_TRUE(std::any_of(cells.begin(), cells.end(), [&](int cell) {
        return g.CellCenterX(cell % g.cols) == v.x && g.CellCenterY(cell / g.cols) == v.y;
      }));
    }
  }
}

// Clusters fill rows: blobs with many cells per row (and gaps) in any order give the hull of all
// their centres, the same for every order of the cells.
TEST(HullTest, DenseBlobsInAnyOrderGiveTheHullOfEveryCentre) {
  const GridGeometry g = Geometry();
  std::mt19937 rng(9);
  for (int trial = 0; trial < 200; ++trial) {
    const int r0 = static_cast<int>(rng() % (g.rows - 12)),
              c0 = static_cast<int>(rng() % (g.cols - 12));
    std::vector<int> cells;
    for (int r = r0; r < r0 + 12; ++r) {
      for (int c = c0; c < c0 + 12; ++c) {
        if (rng() % 3 != 0) cells.push_back(r * g.cols + c);
      }
    }
    const std::vector<Point2> hull = CellHullWorld(g, cells);
    std::shuffle(cells.begin(), cells.end(), rng);
    const std::vector<Point2> shuffled = CellHullWorld(g, cells);
    ASSERT_EQ(shuffled.size(), hull.size());
    for (std::size_t i = 0; i < hull.size(); ++i) {
      EXPECT_EQ(shuffled[i].x, hull[i].x);
      EXPECT_EQ(shuffled[i].y, hull[i].y);
    }
    ASSERT_GE(hull.size(), 3u);
    for (std::size_t i = 0; i < hull.size(); ++i) {
      const Point2& a = hull[i];
      const Point2& b = hull[(i + 1) % hull.size()];
      EXPECT_GT(Cross(a, b, hull[(i + 2) % hull.size()]), 1e-12) << "not strictly convex";
      for (int cell : cells) {
        const Point2 p{g.CellCenterX(cell % g.cols), g.CellCenterY(cell / g.cols)};
        EXPECT_GE(Cross(a, b, p), -1e-9) << "centre outside the hull";
      }
    }
    for (std::size_t i = 1; i < hull.size(); ++i) {  // starts at the smallest x, then y
      EXPECT_TRUE(hull[0].x < hull[i].x || (hull[0].x == hull[i].x && hull[0].y < hull[i].y));
    }
  }
}

}  // namespace
}  // namespace dog
