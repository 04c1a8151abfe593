#include "client/dogctl/annotation_geometry.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "opencv2/imgproc.hpp"

namespace dog::dogctl {

PixelPoint WorldToPixel(const GridGeometry& g, const Point2& w) {
  return {(w.x - g.origin_x_m) / g.cell_size_m, (g.origin_y_m - w.y) / g.cell_size_m};
}

Point2 PixelToWorld(const GridGeometry& g, const PixelPoint& p) {
  return {g.origin_x_m + p.x * g.cell_size_m, g.origin_y_m - p.y * g.cell_size_m};
}

std::vector<PixelPoint> CornerPolygon(const GridGeometry& geometry, std::span<const Point2> hull) {
  std::vector<cv::Point2d> corners;
  for (const Point2& w : hull) {
    const PixelPoint c = WorldToPixel(geometry, w);
    // Centres sit at k + 0.5; snapping to that lattice removes the metre round trip's error.
    const double cx = std::floor(c.x) + 0.5, cy = std::floor(c.y) + 0.5;
    for (double dx : {-0.5, 0.5}) {
      for (double dy : {-0.5, 0.5}) corners.emplace_back(cx + dx, cy + dy);
    }
  }
  std::vector<PixelPoint> polygon;
  if (corners.empty()) return polygon;
  std::vector<cv::Point2f> in(corners.begin(), corners.end()), out;
  cv::convexHull(in, out, /*clockwise=*/true);
  for (const cv::Point2f& p : out) polygon.push_back({p.x, p.y});
  return polygon;
}

bool StrictlyInside(std::span<const PixelPoint> polygon, const PixelPoint& p) {
  constexpr double kEdge = 1e-9;
  bool inside = false;
  const std::size_t n = polygon.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const PixelPoint& a = polygon[i];
    const PixelPoint& b = polygon[j];
    // On the segment a-b?
    const double cross = (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    if (std::abs(cross) <= kEdge * std::max(len, 1.0) && p.x >= std::min(a.x, b.x) - kEdge &&
        p.x <= std::max(a.x, b.x) + kEdge && p.y >= std::min(a.y, b.y) - kEdge &&
        p.y <= std::max(a.y, b.y) + kEdge) {
      return false;
    }
    if ((a.y > p.y) != (b.y > p.y)) {
      const double x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
      if (p.x < x) inside = !inside;
    }
  }
  return inside;
}

std::vector<int> CellsInPolygon(const GridGeometry& g, std::span<const PixelPoint> polygon) {
  std::vector<int> cells;
  if (polygon.size() < 3) return cells;
  double x0 = polygon[0].x, x1 = x0, y0 = polygon[0].y, y1 = y0;
  for (const PixelPoint& p : polygon) {
    x0 = std::min(x0, p.x);
    x1 = std::max(x1, p.x);
    y0 = std::min(y0, p.y);
    y1 = std::max(y1, p.y);
  }
  const int c0 = std::max(0, static_cast<int>(std::floor(x0 - 0.5)));
  const int c1 = std::min(g.cols - 1, static_cast<int>(std::ceil(x1)));
  const int r0 = std::max(0, static_cast<int>(std::floor(y0 - 0.5)));
  const int r1 = std::min(g.rows - 1, static_cast<int>(std::ceil(y1)));
  for (int r = r0; r <= r1; ++r) {
    for (int c = c0; c <= c1; ++c) {
      if (StrictlyInside(polygon, {c + 0.5, r + 0.5})) cells.push_back(r * g.cols + c);
    }
  }
  return cells;
}

double PolygonArea(std::span<const PixelPoint> polygon) {
  double twice = 0.0;
  const std::size_t n = polygon.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    twice += polygon[j].x * polygon[i].y - polygon[i].x * polygon[j].y;
  }
  return std::abs(twice) / 2.0;
}

std::vector<double> PolygonBbox(std::span<const PixelPoint> polygon) {
  if (polygon.empty()) return {0, 0, 0, 0};
  double x0 = polygon[0].x, x1 = x0, y0 = polygon[0].y, y1 = y0;
  for (const PixelPoint& p : polygon) {
    x0 = std::min(x0, p.x);
    x1 = std::max(x1, p.x);
    y0 = std::min(y0, p.y);
    y1 = std::max(y1, p.y);
  }
  return {x0, y0, x1 - x0, y1 - y0};
}

}  // namespace dog::dogctl
