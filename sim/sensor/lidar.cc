#include "sim/sensor/lidar.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

namespace dog::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxPorous = 4;

struct BeamHits {
  double solid_t = kInf;
  uint8_t solid_source = 0;
  int porous_count = 0;
  std::array<RaySpan, kMaxPorous> porous;
  std::array<double, kMaxPorous> porous_rate;
};

// Calls fn(beam) for every beam whose direction can hit `poly` (angular span seen from origin).
template <typename Fn>
void ForBeamsCovering(const Polygon& poly, const Vec2& origin, double angle0, double step,
                      int beams, Fn&& fn) {
  if (PointInPolygon(origin, poly)) {
    for (int b = 0; b < beams; ++b) fn(b);
    return;
  }
  const Vec2 d0 = poly[0] - origin;
  const double ref = std::atan2(d0.y(), d0.x());
  double lo = 0.0, hi = 0.0;
  for (const Vec2& v : poly) {
    const Vec2 d = v - origin;
    const double a = WrapAngle(std::atan2(d.y(), d.x()) - ref);
    lo = std::min(lo, a);
    hi = std::max(hi, a);
  }
  const int b0 = static_cast<int>(std::floor((ref + lo - angle0) / step));
  const int b1 = static_cast<int>(std::ceil((ref + hi - angle0) / step));
  for (int b = b0; b <= b1; ++b) fn(((b % beams) + beams) % beams);
}

bool WithinRange(const Bounds& b, const Vec2& origin, double range) {
  const Vec2 nearest = origin.cwiseMax(b.min).cwiseMin(b.max);
  return (nearest - origin).norm() <= range;
}

}  // namespace

double TraceSolid(const World& world, const Vec2& origin, const Vec2& dir, double max_range) {
  double best = kInf;
  for (const StaticObstacle& s : world.statics) {
    if (s.penetration_per_m > 0.0 || !WithinRange(s.bounds, origin, max_range)) continue;
    if (auto span = IntersectRayPolygon(origin, dir, s.polygon)) best = std::min(best, span->t_in);
  }
  for (const Agent& a : world.agents) {
    if (auto span = IntersectRayPolygon(origin, dir, a.Footprint())) {
      best = std::min(best, span->t_in);
    }
  }
  return best <= max_range ? best : kInf;
}

LidarScan ScanWorld(const World& world, const LidarParams& params, Rng& rng) {
  LidarScan scan;
  const int n = std::max(1, params.beams);
  scan.origin = world.ego.pose.position;
  scan.angle0_rad = 0.0;
  scan.angle_step_rad = 2.0 * std::numbers::pi / n;
  scan.range_m.assign(n, -1.0f);
  scan.source.assign(n, 0);
  std::vector<BeamHits> hits(n);
  std::vector<Vec2> dirs(n);
  for (int b = 0; b < n; ++b) {
    const double a = scan.angle0_rad + b * scan.angle_step_rad;
    dirs[b] = Vec2(std::cos(a), std::sin(a));
  }
  const Vec2& o = scan.origin;
  auto add_solid = [&](const Polygon& poly, uint8_t source) {
    ForBeamsCovering(poly, o, scan.angle0_rad, scan.angle_step_rad, n, [&](int b) {
      if (auto span = IntersectRayPolygon(o, dirs[b], poly)) {
        if (span->t_in < hits[b].solid_t) {
          hits[b].solid_t = span->t_in;
          hits[b].solid_source = source;
        }
      }
    });
  };
  for (const StaticObstacle& s : world.statics) {
    if (!WithinRange(s.bounds, o, params.max_range_m)) continue;
    if (s.penetration_per_m <= 0.0) {
      add_solid(s.polygon, 1);
      continue;
    }
    ForBeamsCovering(s.polygon, o, scan.angle0_rad, scan.angle_step_rad, n, [&](int b) {
      auto span = IntersectRayPolygon(o, dirs[b], s.polygon);
      if (!span) return;
      BeamHits& h = hits[b];
      if (h.porous_count < kMaxPorous) {
        h.porous[h.porous_count] = *span;
        h.porous_rate[h.porous_count] = s.penetration_per_m * params.porous_scale;
        ++h.porous_count;
      }
    });
  }
  for (const Agent& a : world.agents) {
    const Polygon fp = a.Footprint();
    if (!WithinRange(PolygonBounds(fp), o, params.max_range_m)) continue;
    add_solid(fp, 3);
  }
  for (int b = 0; b < n; ++b) {
    BeamHits& h = hits[b];
    double t = h.solid_t;
    uint8_t src = h.solid_source;
    // Porous obstacles front to back: the beam returns after an exponential depth, or passes.
    std::array<int, kMaxPorous> order{0, 1, 2, 3};
    std::sort(order.begin(), order.begin() + h.porous_count,
              [&](int i, int j) { return h.porous[i].t_in < h.porous[j].t_in; });
    for (int k = 0; k < h.porous_count; ++k) {
      const RaySpan& sp = h.porous[order[k]];
      if (sp.t_in >= t) break;
      const double depth = rng.Exponential(std::max(h.porous_rate[order[k]], 1e-6));
      if (sp.t_in + depth < std::min(sp.t_out, t)) {
        t = sp.t_in + depth;
        src = 2;
        break;
      }
    }
    if (rng.Bernoulli(params.spurious_prob)) {
      const double limit = std::min(std::isfinite(t) ? t : params.max_range_m, params.max_range_m);
      if (limit > params.min_range_m + 0.5) {
        t = rng.Uniform(params.min_range_m, limit);
        src = 4;
      }
    }
    if (!std::isfinite(t) || rng.Bernoulli(params.dropout_prob)) continue;
    t += rng.Normal(0.0, params.range_noise_m);
    if (t < params.min_range_m || t > params.max_range_m) continue;
    scan.range_m[b] = static_cast<float>(t);
    scan.source[b] = src;
  }
  return scan;
}

}  // namespace dog::sim
