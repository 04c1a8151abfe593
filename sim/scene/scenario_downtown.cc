// Downtown street and limited-traffic zone (thesis §4.1.1: "pedestrians, bicycles and vehicles
// with a lower speed as well as parked vehicles"; Figure 4.3 lower row).
#include <cmath>
#include <numbers>

#include "sim/scene/scenario_builder.h"
#include "sim/scene/scenarios.h"

namespace dog::sim {
namespace {
constexpr double kPi = std::numbers::pi;
}  // namespace

// Street along x: one lane each way (|y| = 1.8), bike lanes (|y| = 3.5), parallel parking
// (|y| = 5.3), sidewalks (6.5 < |y| < 10.5), buildings from |y| = 10.5. Signalised mid-block
// crossings every 100 m; side streets every 130 m.
World MakeDowntown(uint64_t seed) {
  World w(seed);
  Rng& rng = w.rng();
  constexpr double kX0 = -250.0, kX1 = 450.0;
  const double crossings[] = {40.0, 140.0, 240.0, 340.0};
  const double t0 = rng.Uniform(0.0, 45.0);
  w.lights.push_back({45.0, t0, 28.0});         // 0: cars
  w.lights.push_back({45.0, t0 + 30.0, 13.0});  // 1: pedestrians
  const int east = AddPath(w, LinePoints(Vec2(kX0, -1.8), Vec2(kX1, -1.8), 2.0));
  const int west = AddPath(w, LinePoints(Vec2(kX1, 1.8), Vec2(kX0, 1.8), 2.0));
  const int bike_e = AddPath(w, LinePoints(Vec2(kX0, -3.5), Vec2(kX1, -3.5), 2.0));
  const int bike_w = AddPath(w, LinePoints(Vec2(kX1, 3.5), Vec2(kX0, 3.5), 2.0));
  for (double xc : crossings) {
    AddStop(w, east, Vec2(xc - 4.0, -1.8), 0);
    AddStop(w, bike_e, Vec2(xc - 4.0, -3.5), 0);
    AddStop(w, west, Vec2(xc + 4.0, 1.8), 0);
    AddStop(w, bike_w, Vec2(xc + 4.0, 3.5), 0);
    for (int dir : {-1, 1}) {
      const int p = AddPath(
          w, LinePoints(Vec2(xc + dir * 0.8, dir * 9.0), Vec2(xc + dir * 0.8, -dir * 12.0), 0.5));
      AddStop(w, p, Vec2(xc + dir * 0.8, dir * 6.6), 1);
      AddSpawner(w, p, AgentClass::kPedestrian, 0.06, 1.0, 1.7);
    }
  }
  AddSpawner(w, east, AgentClass::kCar, 0.12, 8.0, 12.0, 0.05);
  AddSpawner(w, west, AgentClass::kCar, 0.12, 8.0, 12.0, 0.05);
  AddSpawner(w, bike_e, AgentClass::kCyclist, 0.04, 3.5, 6.5);
  AddSpawner(w, bike_w, AgentClass::kCyclist, 0.04, 3.5, 6.5);
  // Sidewalk pedestrians, both directions, two "lanes" per sidewalk.
  for (int side : {-1, 1}) {
    for (double y : {7.6, 9.2}) {
      const int a = AddPath(w, LinePoints(Vec2(kX0, side * y), Vec2(kX1, side * y), 1.0));
      const int b =
          AddPath(w, LinePoints(Vec2(kX1, side * (y + 0.1)), Vec2(kX0, side * (y + 0.1)), 1.0));
      AddSpawner(w, a, AgentClass::kPedestrian, 0.08, 1.0, 1.6);
      AddSpawner(w, b, AgentClass::kPedestrian, 0.08, 1.0, 1.6);
    }
  }
  // Parked cars between crossings (not within 8 m of a crossing).
  std::vector<std::pair<double, double>> clear;
  double prev = kX0;
  for (double xc : crossings) {
    for (int side : {-1, 1}) {
      AddParkedRow(w, Vec2(prev + 8.0, side * 5.3), Vec2(xc - 8.0, side * 5.3), 6.5,
                   side < 0 ? 0.0 : kPi, 0.7);
    }
    prev = xc;
  }
  for (int side : {-1, 1}) {
    AddParkedRow(w, Vec2(prev + 8.0, side * 5.3), Vec2(kX1, side * 5.3), 6.5, side < 0 ? 0.0 : kPi,
                 0.7);
    AddTreeRow(w, Vec2(kX0, side * 6.9), Vec2(kX1, side * 6.9), 14.0, 0.9, 1.6, 0.3);
    AddPoleRow(w, Vec2(kX0, side * 6.8), Vec2(kX1, side * 6.8), 25.0);
    AddBuildingRow(w, kX0, kX1, side * 10.6, side, 18.0, 0.08);
    AddStandingPedestrians(w, Vec2(kX0 + 200.0, side > 0 ? 7.2 : -10.0),
                           Vec2(kX0 + 600.0, side > 0 ? 10.0 : -7.2), 6);
  }
  SetEgo(w, east, rng.Uniform(8.0, 11.0), rng.Uniform(150.0, 220.0));
  return w;
}

// Limited-traffic zone: a 9-m shared surface between close facades. Pedestrians walk everywhere
// (along, across, diagonally), cyclists and a few delivery vehicles at walking-to-cycling speed.
World MakeLimitedTraffic(uint64_t seed) {
  World w(seed);
  Rng& rng = w.rng();
  constexpr double kX0 = -150.0, kX1 = 250.0, kHalf = 4.5;
  const int east = AddPath(w, LinePoints(Vec2(kX0, -1.4), Vec2(kX1, -1.4), 1.0));
  const int west = AddPath(w, LinePoints(Vec2(kX1, 1.4), Vec2(kX0, 1.4), 1.0));
  AddSpawner(w, east, AgentClass::kCar, 0.02, 3.0, 5.0);
  AddSpawner(w, west, AgentClass::kCar, 0.02, 3.0, 5.0);
  AddSpawner(w, east, AgentClass::kCyclist, 0.05, 3.0, 5.0);
  AddSpawner(w, west, AgentClass::kCyclist, 0.05, 3.0, 5.0);
  for (int i = 0; i < 6; ++i) {
    const double y = rng.Uniform(-3.8, 3.8);
    const int a = AddPath(w, LinePoints(Vec2(kX0, y), Vec2(kX1, y + rng.Uniform(-1.0, 1.0)), 1.0));
    const int b =
        AddPath(w, LinePoints(Vec2(kX1, -y), Vec2(kX0, -y + rng.Uniform(-1.0, 1.0)), 1.0));
    AddSpawner(w, a, AgentClass::kPedestrian, 0.07, 0.8, 1.5);
    AddSpawner(w, b, AgentClass::kPedestrian, 0.07, 0.8, 1.5);
  }
  // Crossing and diagonal walkers from doorways; they pause at the kerb line before stepping out.
  for (double x = kX0 + 20.0; x < kX1; x += rng.Uniform(12.0, 25.0)) {
    const int side = rng.Bernoulli(0.5) ? 1 : -1;
    const double dx = rng.Uniform(-8.0, 8.0);
    const int p = AddPath(
        w, LinePoints(Vec2(x, side * (kHalf + 0.5)), Vec2(x + dx, -side * (kHalf + 0.5)), 0.5));
    AddStop(w, p, Vec2(x, side * (kHalf - 0.3)), -1, rng.Uniform(0.5, 4.0));
    AddSpawner(w, p, AgentClass::kPedestrian, 0.02, 0.8, 1.4);
  }
  // Facades (nearly continuous, doorway recesses), planters and bollards.
  for (int side : {-1, 1}) {
    AddBuildingRow(w, kX0, kX1, side * kHalf, side, 15.0, 0.03);
    for (double x = kX0 + 10.0; x < kX1; x += rng.Uniform(15.0, 30.0)) {
      AddHedge(w, Vec2(x, side * (kHalf - 0.6)), 0.0, rng.Uniform(1.2, 3.0), 0.9,
               rng.Uniform(1.0, 2.0));
    }
    AddPoleRow(w, Vec2(kX0, side * (kHalf - 0.3)), Vec2(kX1, side * (kHalf - 0.3)), 9.0);
  }
  AddStandingPedestrians(w, Vec2(kX0 + 100.0, -3.5), Vec2(kX0 + 350.0, 3.5), 12);
  SetEgo(w, east, rng.Uniform(3.5, 5.0), rng.Uniform(120.0, 160.0));
  return w;
}

}  // namespace dog::sim
