#include "core/objects/hull.h"

#include <algorithm>
#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace dog {
namespace {

// Lattice point in world orientation: (col, -row), so that orientation tests match world axes
// (rows grow with -y).
struct Lattice {
  int64_t x;
  int64_t y;
};

int64_t Cross(const Lattice& o, const Lattice& a, const Lattice& b) {
  return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

int64_t TwiceSignedArea(const std::vector<Lattice>& poly) {
  int64_t area = 0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Lattice& a = poly[i];
    const Lattice& b = poly[(i + 1) % poly.size()];
    area += a.x * b.y - b.x * a.y;
  }
  return area;
}

bool LexLess(const Lattice& a, const Lattice& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); }

// The leftmost and rightmost cell of every row `cells` touch, as (col, row) points: every other
// cell lies on the segment between its row's two, so the hull of these is the hull of all.
std::vector<cv::Point> RowExtremes(const GridGeometry& geometry, std::span<const int> cells) {
  int first_row = geometry.rows, last_row = -1;
  for (const int cell : cells) {
    const int row = cell / geometry.cols;
    first_row = std::min(first_row, row);
    last_row = std::max(last_row, row);
  }
  const std::size_t rows = static_cast<std::size_t>(last_row - first_row + 1);
  std::vector<int> lo(rows, geometry.cols), hi(rows, -1);
  for (const int cell : cells) {
    const std::size_t r = static_cast<std::size_t>(cell / geometry.cols - first_row);
    const int col = cell % geometry.cols;
    lo[r] = std::min(lo[r], col);
    hi[r] = std::max(hi[r], col);
  }
  std::vector<cv::Point> points;
  points.reserve(2 * rows);
  for (std::size_t r = 0; r < rows; ++r) {
    if (hi[r] < 0) continue;  // a row without cells between two with some
    const int row = first_row + static_cast<int>(r);
    points.emplace_back(lo[r], row);
    if (hi[r] != lo[r]) points.emplace_back(hi[r], row);
  }
  return points;
}

}  // namespace

std::vector<Point2> CellHullWorld(const GridGeometry& geometry, std::span<const int> cells) {
  if (cells.empty()) return {};
  const std::vector<cv::Point> points = RowExtremes(geometry, cells);
  std::vector<cv::Point> hull_points;
  cv::convexHull(points, hull_points, /*clockwise=*/false, /*returnPoints=*/true);

  std::vector<Lattice> poly;
  poly.reserve(hull_points.size());
  for (const cv::Point& p : hull_points) poly.push_back({p.x, -static_cast<int64_t>(p.y)});

  if (poly.size() >= 3 && TwiceSignedArea(poly) == 0) {
    // All centres on one line: keep the two extreme points.
    const auto [lo, hi] = std::minmax_element(poly.begin(), poly.end(), LexLess);
    poly = {*lo, *hi};
  }
  if (poly.size() == 2 && poly[0].x == poly[1].x && poly[0].y == poly[1].y) poly.resize(1);
  if (poly.size() >= 3) {
    if (TwiceSignedArea(poly) < 0) std::reverse(poly.begin(), poly.end());
    // Drop vertices on the segment between their neighbours (collinear or repeated).
    bool removed = true;
    while (removed && poly.size() > 3) {
      removed = false;
      for (std::size_t i = 0; i < poly.size(); ++i) {
        const Lattice& prev = poly[(i + poly.size() - 1) % poly.size()];
        const Lattice& next = poly[(i + 1) % poly.size()];
        if (Cross(prev, poly[i], next) == 0) {
          poly.erase(poly.begin() + static_cast<std::ptrdiff_t>(i));
          removed = true;
          break;
        }
      }
    }
  }
  // Start at the smallest x, then smallest y.
  std::rotate(poly.begin(), std::min_element(poly.begin(), poly.end(), LexLess), poly.end());

  std::vector<Point2> hull;
  hull.reserve(poly.size());
  for (const Lattice& p : poly) {
    hull.push_back({geometry.CellCenterX(static_cast<double>(p.x)),
                    geometry.CellCenterY(static_cast<double>(-p.y))});
  }
  return hull;
}

}  // namespace dog
