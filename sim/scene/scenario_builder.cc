#include "sim/scene/scenario_builder.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dog::sim {
namespace {

bool Overlaps(double a0, double a1, const std::vector<std::pair<double, double>>& clear) {
  for (const auto& [c0, c1] : clear) {
    if (a1 > c0 && a0 < c1) return true;
  }
  return false;
}

}  // namespace

std::vector<Vec2> LinePoints(const Vec2& a, const Vec2& b, double step) {
  const double len = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
  std::vector<Vec2> pts;
  pts.reserve(n + 1);
  for (int i = 0; i <= n; ++i) pts.push_back(a + (b - a) * (static_cast<double>(i) / n));
  return pts;
}

std::vector<Vec2> ArcPoints(const Vec2& center, double radius, double a0, double a1, double step) {
  const double len = std::abs(a1 - a0) * radius;
  const int n = std::max(2, static_cast<int>(std::ceil(len / step)));
  std::vector<Vec2> pts;
  for (int i = 0; i <= n; ++i) {
    const double a = a0 + (a1 - a0) * i / n;
    pts.push_back(center + radius * Vec2(std::cos(a), std::sin(a)));
  }
  return pts;
}

std::vector<Vec2> Concat(std::initializer_list<std::vector<Vec2>> parts) {
  std::vector<Vec2> out;
  for (const auto& p : parts) {
    for (const Vec2& v : p) {
      if (!out.empty() && (out.back() - v).norm() < 1e-6) continue;
      out.push_back(v);
    }
  }
  return out;
}

int AddPath(World& w, std::vector<Vec2> points) {
  w.paths.emplace_back(std::move(points));
  return static_cast<int>(w.paths.size()) - 1;
}

void AddStop(World& w, int path, const Vec2& at, int light, double wait_s) {
  Path& p = w.paths[path];
  // Arc length of the closest vertex (paths are densely sampled).
  double best = std::numeric_limits<double>::infinity(), s_best = 0.0, acc = 0.0;
  const auto& pts = p.points();
  for (size_t i = 0; i < pts.size(); ++i) {
    if (i > 0) acc += (pts[i] - pts[i - 1]).norm();
    const double d = (pts[i] - at).norm();
    if (d < best) {
      best = d;
      s_best = acc;
    }
  }
  p.stops.push_back({s_best, light, wait_s});
  std::sort(p.stops.begin(), p.stops.end(),
            [](const Path::Stop& a, const Path::Stop& b) { return a.s < b.s; });
}

void AddBuildingRow(World& w, double x0, double x1, double face_y, int side, double depth,
                    double gap_prob, const std::vector<std::pair<double, double>>& keep_clear) {
  Rng& rng = w.rng();
  double x = x0;
  while (x < x1) {
    const double len = rng.Uniform(8.0, 30.0);
    const double b0 = x, b1 = std::min(x + len, x1);
    if (!rng.Bernoulli(gap_prob) && !Overlaps(b0, b1, keep_clear) && b1 - b0 > 3.0) {
      const double setback = rng.Uniform(0.0, 1.5);
      const double d = depth * rng.Uniform(0.6, 1.0);
      const double y_near = face_y + side * setback, y_far = y_near + side * d;
      const double ylo = std::min(y_near, y_far), yhi = std::max(y_near, y_far);
      w.AddStatic({Vec2(b0, ylo), Vec2(b1, ylo), Vec2(b1, yhi), Vec2(b0, yhi)},
                  StaticKind::kBuilding);
    }
    x = b1 + rng.Uniform(1.0, 6.0);
  }
}

void AddBuildingColumn(World& w, double y0, double y1, double face_x, int side, double depth,
                       double gap_prob, const std::vector<std::pair<double, double>>& keep_clear) {
  Rng& rng = w.rng();
  double y = y0;
  while (y < y1) {
    const double len = rng.Uniform(8.0, 30.0);
    const double b0 = y, b1 = std::min(y + len, y1);
    if (!rng.Bernoulli(gap_prob) && !Overlaps(b0, b1, keep_clear) && b1 - b0 > 3.0) {
      const double setback = rng.Uniform(0.0, 1.5);
      const double d = depth * rng.Uniform(0.6, 1.0);
      const double x_near = face_x + side * setback, x_far = x_near + side * d;
      const double xlo = std::min(x_near, x_far), xhi = std::max(x_near, x_far);
      w.AddStatic({Vec2(xlo, b0), Vec2(xhi, b0), Vec2(xhi, b1), Vec2(xlo, b1)},
                  StaticKind::kBuilding);
    }
    y = b1 + rng.Uniform(1.0, 6.0);
  }
}

void AddTreeRow(World& w, const Vec2& a, const Vec2& b, double spacing, double r_min, double r_max,
                double skip_prob) {
  Rng& rng = w.rng();
  const double len = (b - a).norm();
  const Vec2 dir = (b - a) / std::max(len, 1e-9);
  for (double s = rng.Uniform(0.0, spacing); s < len; s += spacing * rng.Uniform(0.7, 1.3)) {
    if (rng.Bernoulli(skip_prob)) continue;
    const Vec2 c = a + s * dir;
    w.AddStatic(RegularPolygon(c, rng.Uniform(r_min, r_max), 8), StaticKind::kVegetation,
                rng.Uniform(0.5, 1.2));
  }
}

void AddPoleRow(World& w, const Vec2& a, const Vec2& b, double spacing) {
  const double len = (b - a).norm();
  const Vec2 dir = (b - a) / std::max(len, 1e-9);
  for (double s = 0.5 * spacing; s < len; s += spacing) {
    w.AddStatic(BoxCorners(a + s * dir, 0.0, 0.3, 0.3), StaticKind::kPole);
  }
}

void AddHedge(World& w, const Vec2& center, double yaw, double length, double width,
              double penetration_per_m) {
  w.AddStatic(BoxCorners(center, yaw, length, width), StaticKind::kVegetation, penetration_per_m);
}

void AddWall(World& w, const Vec2& a, const Vec2& b, double thickness) {
  const Vec2 d = b - a;
  w.AddStatic(BoxCorners(0.5 * (a + b), std::atan2(d.y(), d.x()), d.norm(), thickness),
              StaticKind::kWall);
}

void AddParkedRow(World& w, const Vec2& a, const Vec2& b, double pitch, double yaw,
                  double occupancy) {
  Rng& rng = w.rng();
  const double len = (b - a).norm();
  const Vec2 dir = (b - a) / std::max(len, 1e-9);
  for (double s = 0.5 * pitch; s < len; s += pitch) {
    if (!rng.Bernoulli(occupancy)) continue;
    const bool truck = rng.Bernoulli(0.05);
    Agent car = w.MakeAgent(truck ? AgentClass::kTruck : AgentClass::kCar, -1, 0.0);
    if (truck) car.length_m = std::min(car.length_m, 7.5);
    // Parallel slots are as long as the pitch; perpendicular slots are 2.5 m wide.
    const bool parallel = std::abs(std::sin(yaw - std::atan2(dir.y(), dir.x()))) < 0.5;
    if (parallel) car.length_m = std::min(car.length_m, pitch - 0.8);
    car.pose.position = a + s * dir + Vec2(rng.Normal(0.0, 0.1), rng.Normal(0.0, 0.1));
    car.pose.yaw_rad = WrapAngle(yaw + rng.Normal(0.0, 0.03));
    w.AddAgent(std::move(car));
  }
}

void AddStandingPedestrians(World& w, const Vec2& min, const Vec2& max, int count) {
  Rng& rng = w.rng();
  for (int i = 0; i < count; ++i) {
    Agent p = w.MakeAgent(AgentClass::kPedestrian, -1, 0.0);
    p.pose.position = Vec2(rng.Uniform(min.x(), max.x()), rng.Uniform(min.y(), max.y()));
    p.pose.yaw_rad = rng.Uniform(-3.14159, 3.14159);
    w.AddAgent(std::move(p));
  }
}

void AddSpawner(World& w, int path, AgentClass cls, double rate_per_s, double v_min, double v_max,
                double truck_fraction) {
  Spawner sp;
  sp.path = path;
  sp.cls = cls;
  sp.rate_per_s = rate_per_s;
  sp.speed_min_mps = v_min;
  sp.speed_max_mps = v_max;
  sp.truck_fraction = truck_fraction;
  sp.next_time_s = w.rng().Exponential(rate_per_s);
  w.spawners.push_back(sp);
}

void SetEgo(World& w, int path, double desired_speed_mps, double s0) {
  Agent ego = w.MakeAgent(AgentClass::kCar, path, desired_speed_mps);
  ego.id = 0;
  ego.length_m = 4.7;
  ego.width_m = 1.9;
  ego.s = s0;
  ego.speed_mps = 0.8 * desired_speed_mps;  // joins traffic already rolling
  const Path& p = w.paths[path];
  ego.pose.position = p.PositionAt(s0);
  ego.pose.yaw_rad = p.HeadingAt(s0);
  while (ego.next_stop < static_cast<int>(p.stops.size()) && p.stops[ego.next_stop].s < s0) {
    ++ego.next_stop;
  }
  w.ego = ego;
}

}  // namespace dog::sim
