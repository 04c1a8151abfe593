// Signalised four-lane intersection (thesis Figure 4.3, "left turn on a traffic light"). Roads
// along x and y cross at the origin; two lanes per direction (inner at 1.75 m, outer at 5.25 m
// from the centre line). Signal plan (70-s cycle): E-W straight/right, E-W protected left,
// N-S straight/right, N-S protected left; pedestrians cross with the parallel straight phase.
#include <cmath>
#include <numbers>

#include "sim/scene/scenario_builder.h"
#include "sim/scene/scenarios.h"

namespace dog::sim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kInner = 1.75, kOuter = 5.25, kStop = 13.0, kFar = 160.0;

// Rotates a point by k * 90 degrees about the origin (approach k comes from direction k).
Vec2 Rot(const Vec2& p, int k) {
  const double a = k * kPi / 2.0;
  return Vec2(std::cos(a) * p.x() - std::sin(a) * p.y(), std::sin(a) * p.x() + std::cos(a) * p.y());
}
std::vector<Vec2> Rot(std::vector<Vec2> pts, int k) {
  for (Vec2& p : pts) p = Rot(p, k);
  return pts;
}

}  // namespace

World MakeIntersection(uint64_t seed) {
  World w(seed);
  Rng& rng = w.rng();
  const double t0 = rng.Uniform(0.0, 70.0);
  // Lights: 0 E-W straight, 1 E-W left, 2 N-S straight, 3 N-S left, 4 peds crossing N-S road
  // (with E-W straight), 5 peds crossing E-W road (with N-S straight).
  w.lights.push_back({70.0, t0 + 0.0, 22.0});
  w.lights.push_back({70.0, t0 + 24.0, 8.0});
  w.lights.push_back({70.0, t0 + 35.0, 22.0});
  w.lights.push_back({70.0, t0 + 59.0, 8.0});
  w.lights.push_back({70.0, t0 + 1.0, 14.0});
  w.lights.push_back({70.0, t0 + 36.0, 14.0});
  // Approach k = 0 comes from the west driving east (lanes at y < 0); others are rotations.
  const int ego_approach = 0;
  const int ego_move = static_cast<int>(rng.UniformInt(0, 2));  // 0 left, 1 straight, 2 right
  int ego_path = -1;
  for (int k = 0; k < 4; ++k) {
    const int straight_light = (k % 2 == 0) ? 0 : 2;
    const int left_light = straight_light + 1;
    // Straight, both lanes.
    for (double y : {kInner, kOuter}) {
      const int p = AddPath(w, Rot(LinePoints(Vec2(-kFar, -y), Vec2(kFar, -y), 2.0), k));
      AddStop(w, p, Rot(Vec2(-kStop, -y), k), straight_light);
      AddSpawner(w, p, AgentClass::kCar, 0.12, 10.0, 14.0, 0.08);
      if (k == ego_approach && ego_move == 1 && y == kInner) ego_path = p;
    }
    // Left turn from the inner lane: arc about (-kStop, kStop) ... ends heading north on the
    // inner northbound lane x = +kInner.
    {
      const Vec2 c(-kStop + 0.0, kStop);  // arc centre (west approach, turning north)
      const double r_x = kStop + kInner, r_y = kStop + kInner;
      std::vector<Vec2> arc;
      for (int i = 0; i <= 40; ++i) {  // elliptic quarter from (-kStop, -kInner) to (kInner, kStop)
        const double a = -kPi / 2.0 + (kPi / 2.0) * i / 40.0;
        arc.push_back(c + Vec2(r_x * std::cos(a), r_y * std::sin(a)));
      }
      const int p =
          AddPath(w, Rot(Concat({LinePoints(Vec2(-kFar, -kInner), Vec2(-kStop, -kInner)), arc,
                                 LinePoints(Vec2(kInner, kStop), Vec2(kInner, kFar))}),
                         k));
      AddStop(w, p, Rot(Vec2(-kStop, -kInner), k), left_light);
      AddSpawner(w, p, AgentClass::kCar, 0.03, 9.0, 12.0, 0.0);
      if (k == ego_approach && ego_move == 0) ego_path = p;
    }
    // Right turn from the outer lane onto the outer southbound lane x = -kOuter.
    {
      const Vec2 c(-kStop, -kStop);
      const double r = kStop - kOuter;
      const int p =
          AddPath(w, Rot(Concat({LinePoints(Vec2(-kFar, -kOuter), Vec2(-kStop, -kOuter)),
                                 ArcPoints(c, r, kPi / 2.0, 0.0, 0.4),
                                 LinePoints(Vec2(-kOuter, -kStop), Vec2(-kOuter, -kFar))}),
                         k));
      AddStop(w, p, Rot(Vec2(-kStop, -kOuter), k), straight_light);
      AddSpawner(w, p, AgentClass::kCar, 0.04, 8.0, 11.0, 0.0);
      if (k == ego_approach && ego_move == 2) ego_path = p;
    }
    // Pedestrians crossing the road that approach k drives on, on its west side... one crosswalk
    // per road arm at |coord| = 10, walking both ways; they wait at the curb for their light.
    const int ped_light = (k % 2 == 0) ? 5 : 4;
    for (int dir : {-1, 1}) {
      const int p =
          AddPath(w, Rot(LinePoints(Vec2(-10.0, dir * 12.0), Vec2(-10.0, -dir * 12.0), 0.5), k));
      AddStop(w, p, Rot(Vec2(-10.0, dir * 8.0), k), ped_light);
      AddSpawner(w, p, AgentClass::kPedestrian, 0.05, 1.0, 1.7);
    }
    // Sidewalk walkers along the arm.
    const int walk = AddPath(w, Rot(LinePoints(Vec2(-kFar, -9.5), Vec2(-10.5, -9.5), 1.0), k));
    AddSpawner(w, walk, AgentClass::kPedestrian, 0.03, 1.1, 1.6);
    // Corner blocks: buildings, trees, poles in the quadrant between arm k and arm k+1.
    AddTreeRow(w, Rot(Vec2(-kFar, -11.5), k), Rot(Vec2(-16.0, -11.5), k), 10.0, 1.3, 2.4, 0.35);
    AddPoleRow(w, Rot(Vec2(-kFar, -8.2), k), Rot(Vec2(-14.0, -8.2), k), 30.0);
  }
  // Corner buildings (one block per quadrant, several buildings each).
  for (int sx : {-1, 1}) {
    for (int sy : {-1, 1}) {
      AddBuildingRow(w, sx > 0 ? 16.0 : -kFar, sx > 0 ? kFar : -16.0, sy * 14.0, sy, 22.0, 0.2);
    }
  }
  if (ego_path < 0) ego_path = 0;
  SetEgo(w, ego_path, rng.Uniform(10.0, 13.0), rng.Uniform(40.0, 80.0));
  return w;
}

}  // namespace dog::sim
