// 2-D geometry of the simulated world. World frame: metres, x east, y north, angles in radians
// counter-clockwise from +x. Polygons are convex, counter-clockwise, and closed implicitly.
#ifndef DOG_SIM_SCENE_GEOMETRY_H_
#define DOG_SIM_SCENE_GEOMETRY_H_

#include <Eigen/Core>
#include <optional>
#include <vector>

namespace dog::sim {

using Vec2 = Eigen::Vector2d;
using Polygon = std::vector<Vec2>;  // convex, counter-clockwise

struct Pose2 {
  Vec2 position = Vec2::Zero();
  double yaw_rad = 0.0;
};

// Wraps an angle into (-pi, pi].
double WrapAngle(double a);

// Corners of a box of `length` (along yaw) x `width`, centred at `center`, counter-clockwise
// starting at the rear-right corner.
Polygon BoxCorners(const Vec2& center, double yaw_rad, double length, double width);
// A regular n-gon of circumradius `radius` (n >= 3), counter-clockwise.
Polygon RegularPolygon(const Vec2& center, double radius, int n);
// Polygon grown outwards by `margin` metres (each edge moved out; convex polygons only).
Polygon DilatePolygon(const Polygon& poly, double margin);

// Ray origin + t * dir (|dir| = 1) against a convex polygon: entry and exit distances t >= 0
// (entry 0 when the origin is inside). nullopt when the ray misses.
struct RaySpan {
  double t_in;
  double t_out;
};
std::optional<RaySpan> IntersectRayPolygon(const Vec2& origin, const Vec2& dir,
                                           const Polygon& poly);

bool PointInPolygon(const Vec2& p, const Polygon& poly);

// Axis-aligned bounds.
struct Bounds {
  Vec2 min;
  Vec2 max;
};
Bounds PolygonBounds(const Polygon& poly);

}  // namespace dog::sim

#endif  // DOG_SIM_SCENE_GEOMETRY_H_
