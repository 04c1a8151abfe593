// Six-lane arterial (thesis §4.1.1: "a six-lane street with a speed limit of 45 mph, passing
// manoeuvres of the recording vehicle and of other vehicles, traffic lights where vehicles cross").
// Road along x; eastbound lanes at y < 0, westbound at y > 0; a cross street at x = 250.
#include <cmath>

#include "sim/scene/scenario_builder.h"
#include "sim/scene/scenarios.h"

namespace dog::sim {

World MakeArterial(uint64_t seed) {
  World w(seed);
  Rng& rng = w.rng();
  constexpr double kX0 = -400.0, kX1 = 900.0, kCross = 250.0;
  const double lanes[3] = {2.0, 5.5, 9.0};
  // Lights: arterial green 38 s of a 60-s cycle, cross street the rest (minus clearance).
  const double offset = rng.Uniform(0.0, 60.0);
  w.lights.push_back({60.0, offset, 38.0});         // 0: arterial
  w.lights.push_back({60.0, offset + 41.0, 16.0});  // 1: cross street
  int ego_path = -1;
  const int ego_lane = static_cast<int>(rng.UniformInt(0, 2));
  for (int i = 0; i < 3; ++i) {
    const int east = AddPath(w, LinePoints(Vec2(kX0, -lanes[i]), Vec2(kX1, -lanes[i]), 4.0));
    AddStop(w, east, Vec2(kCross - 12.0, -lanes[i]), 0);
    AddSpawner(w, east, AgentClass::kCar, 0.25 + 0.05 * i, 12.0 + i, 18.0 + i, 0.12);
    const int west = AddPath(w, LinePoints(Vec2(kX1, lanes[i]), Vec2(kX0, lanes[i]), 4.0));
    AddStop(w, west, Vec2(kCross + 12.0, lanes[i]), 0);
    AddSpawner(w, west, AgentClass::kCar, 0.25 + 0.05 * i, 12.0 + i, 18.0 + i, 0.12);
    if (i == ego_lane) ego_path = east;
  }
  // Cross street: two lanes each way.
  for (double x : {kCross + 2.0, kCross + 5.5}) {
    const int north = AddPath(w, LinePoints(Vec2(x, -150.0), Vec2(x, 150.0), 4.0));
    AddStop(w, north, Vec2(x, -13.0), 1);
    AddSpawner(w, north, AgentClass::kCar, 0.08, 9.0, 13.0, 0.05);
  }
  for (double x : {kCross - 2.0, kCross - 5.5}) {
    const int south = AddPath(w, LinePoints(Vec2(x, 150.0), Vec2(x, -150.0), 4.0));
    AddStop(w, south, Vec2(x, 13.0), 1);
    AddSpawner(w, south, AgentClass::kCar, 0.08, 9.0, 13.0, 0.05);
  }
  // Roadside: median hedge (with gaps), poles, trees, buildings.
  for (double x = kX0; x < kX1; x += 40.0) {
    if (std::abs(x - kCross) < 30.0 || rng.Bernoulli(0.3)) continue;
    AddHedge(w, Vec2(x + 15.0, 0.0), 0.0, rng.Uniform(10.0, 25.0), 1.2, rng.Uniform(0.8, 1.6));
  }
  const std::vector<std::pair<double, double>> clear = {{kCross - 14.0, kCross + 14.0}};
  for (int side : {-1, 1}) {
    AddPoleRow(w, Vec2(kX0, side * 11.5), Vec2(kCross - 14.0, side * 11.5), 33.0);
    AddPoleRow(w, Vec2(kCross + 14.0, side * 11.5), Vec2(kX1, side * 11.5), 33.0);
    AddTreeRow(w, Vec2(kX0, side * 13.5), Vec2(kCross - 15.0, side * 13.5), 11.0, 1.4, 2.6, 0.3);
    AddTreeRow(w, Vec2(kCross + 15.0, side * 13.5), Vec2(kX1, side * 13.5), 11.0, 1.4, 2.6, 0.3);
    AddBuildingRow(w, kX0, kX1, side * 18.0, side, 25.0, 0.25, clear);
    AddBuildingColumn(w, 18.0 * (side > 0 ? 1 : -7), 18.0 * (side > 0 ? 7 : -1), kCross - 13.0, -1,
                      20.0, 0.3);
    AddBuildingColumn(w, 18.0 * (side > 0 ? 1 : -7), 18.0 * (side > 0 ? 7 : -1), kCross + 13.0, +1,
                      20.0, 0.3);
  }
  SetEgo(w, ego_path, rng.Uniform(14.0, 17.0), rng.Uniform(330.0, 390.0));
  return w;
}

}  // namespace dog::sim
