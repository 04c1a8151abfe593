#include "sim/scene/geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace dog::sim {

double WrapAngle(double a) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  a = std::fmod(a, kTwoPi);
  if (a <= -std::numbers::pi) a += kTwoPi;
  if (a > std::numbers::pi) a -= kTwoPi;
  return a;
}

Polygon BoxCorners(const Vec2& center, double yaw_rad, double length, double width) {
  const Vec2 f(std::cos(yaw_rad), std::sin(yaw_rad));
  const Vec2 l(-f.y(), f.x());
  const double hl = 0.5 * length, hw = 0.5 * width;
  return {center - hl * f - hw * l, center + hl * f - hw * l, center + hl * f + hw * l,
          center - hl * f + hw * l};
}

Polygon RegularPolygon(const Vec2& center, double radius, int n) {
  Polygon p;
  p.reserve(n);
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * std::numbers::pi * i / n;
    p.emplace_back(center + radius * Vec2(std::cos(a), std::sin(a)));
  }
  return p;
}

Polygon DilatePolygon(const Polygon& poly, double margin) {
  const size_t n = poly.size();
  if (n < 3 || margin == 0.0) return poly;
  // Offset each edge by margin along its outward normal, then intersect neighbouring edges.
  std::vector<Vec2> normals(n);
  for (size_t i = 0; i < n; ++i) {
    const Vec2 e = (poly[(i + 1) % n] - poly[i]).normalized();
    normals[i] = Vec2(e.y(), -e.x());  // outward for counter-clockwise polygons
  }
  Polygon out(n);
  for (size_t i = 0; i < n; ++i) {
    const Vec2& n0 = normals[(i + n - 1) % n];
    const Vec2& n1 = normals[i];
    const Vec2 bis = n0 + n1;
    const double c = 1.0 + n0.dot(n1);  // = |bis|^2 / 2
    out[i] = c > 1e-9 ? Vec2(poly[i] + bis * (margin / c)) : Vec2(poly[i] + margin * n1);
  }
  return out;
}

std::optional<RaySpan> IntersectRayPolygon(const Vec2& origin, const Vec2& dir,
                                           const Polygon& poly) {
  // Cyrus-Beck clipping of the ray against the convex polygon's half-planes.
  double t_in = 0.0, t_out = std::numeric_limits<double>::infinity();
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) {
    const Vec2& a = poly[i];
    const Vec2 e = poly[(i + 1) % n] - a;
    const Vec2 normal(e.y(), -e.x());  // outward
    const double denom = normal.dot(dir);
    const double num = normal.dot(a - origin);  // > 0: origin inside this half-plane
    if (std::abs(denom) < 1e-12) {
      if (num < 0.0) return std::nullopt;  // parallel and outside
      continue;
    }
    const double t = num / denom;
    if (denom < 0.0) {
      t_in = std::max(t_in, t);  // entering
    } else {
      t_out = std::min(t_out, t);  // leaving
    }
    if (t_in > t_out) return std::nullopt;
  }
  if (!std::isfinite(t_out)) return std::nullopt;
  return RaySpan{t_in, t_out};
}

bool PointInPolygon(const Vec2& p, const Polygon& poly) {
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) {
    const Vec2 e = poly[(i + 1) % n] - poly[i];
    const Vec2 d = p - poly[i];
    if (e.x() * d.y() - e.y() * d.x() < 0.0) return false;
  }
  return n >= 3;
}

Bounds PolygonBounds(const Polygon& poly) {
  Bounds b{Vec2::Constant(std::numeric_limits<double>::infinity()),
           Vec2::Constant(-std::numeric_limits<double>::infinity())};
  for (const Vec2& v : poly) {
    b.min = b.min.cwiseMin(v);
    b.max = b.max.cwiseMax(v);
  }
  return b;
}

}  // namespace dog::sim
