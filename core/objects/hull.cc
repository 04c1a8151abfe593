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

}  // namespace

std::vector<Point2> CellHullWorld(const GridGeometry& geometry, std::span<const int> cells) {
  if (cells.empty()) return {};
  std::vector<cv::Point> points;
  points.reserve(cells.size());
  for (const int cell : cells) points.emplace_back(cell % geometry.cols, cell / geometry.cols);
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
