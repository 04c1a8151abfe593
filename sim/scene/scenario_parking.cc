// Shopping-centre parking lot (thesis §4.1.1, "a parking lot of a shopping center with several
// pedestrian crossings"). Rows of perpendicular slots along x, aisles between them, the mall
// facade at y = 46. Cars circulate and leave slots (start from rest); pedestrians walk between
// the cars and the entrance.
#include <cmath>
#include <numbers>

#include "sim/scene/scenario_builder.h"
#include "sim/scene/scenarios.h"

namespace dog::sim {
namespace {
constexpr double kPi = std::numbers::pi;
}  // namespace

World MakeParkingLot(uint64_t seed) {
  World w(seed);
  Rng& rng = w.rng();
  constexpr double kX0 = -70.0, kX1 = 70.0;
  const double aisles[] = {-30.0, -12.0, 6.0, 24.0};       // two-way aisles (lanes at +-1.5 m)
  const double rows[] = {-39.0, -21.0, -3.0, 15.0, 33.0};  // slot-row centres (two slots deep)
  // Parked cars: each row is two back-to-back lines of perpendicular slots.
  for (double yr : rows) {
    AddParkedRow(w, Vec2(kX0 + 8.0, yr - 2.6), Vec2(kX1 - 8.0, yr - 2.6), 2.7, -kPi / 2.0, 0.75);
    AddParkedRow(w, Vec2(kX0 + 8.0, yr + 2.6), Vec2(kX1 - 8.0, yr + 2.6), 2.7, kPi / 2.0, 0.75);
    // Lamp posts on the row centre line, hedges at the row ends.
    AddPoleRow(w, Vec2(kX0 + 8.0, yr), Vec2(kX1 - 8.0, yr), 22.0);
    AddHedge(w, Vec2(kX0 + 5.5, yr), kPi / 2.0, 9.0, 2.5, 1.0);
    AddHedge(w, Vec2(kX1 - 5.5, yr), kPi / 2.0, 9.0, 2.5, 1.0);
  }
  // Mall facade and perimeter trees.
  w.AddStatic({Vec2(kX0 - 30.0, 46.0), Vec2(kX1 + 30.0, 46.0), Vec2(kX1 + 30.0, 80.0),
               Vec2(kX0 - 30.0, 80.0)},
              StaticKind::kBuilding);
  AddTreeRow(w, Vec2(kX0 - 35.0, -50.0), Vec2(kX0 - 35.0, 42.0), 9.0, 1.5, 2.8, 0.2);
  AddTreeRow(w, Vec2(kX1 + 35.0, -50.0), Vec2(kX1 + 35.0, 42.0), 9.0, 1.5, 2.8, 0.2);
  AddWall(w, Vec2(kX0 - 10.0, -52.0), Vec2(kX1 + 10.0, -52.0), 0.4);
  // Circulating traffic in every aisle, both directions.
  std::vector<int> aisle_east, aisle_west;
  for (double ya : aisles) {
    const int e =
        AddPath(w, LinePoints(Vec2(kX0 - 20.0, ya - 1.5), Vec2(kX1 + 20.0, ya - 1.5), 1.0));
    const int wp =
        AddPath(w, LinePoints(Vec2(kX1 + 20.0, ya + 1.5), Vec2(kX0 - 20.0, ya + 1.5), 1.0));
    AddSpawner(w, e, AgentClass::kCar, 0.03, 3.0, 6.0);
    AddSpawner(w, wp, AgentClass::kCar, 0.03, 3.0, 6.0);
    aisle_east.push_back(e);
    aisle_west.push_back(wp);
  }
  // Cars leaving slots: parked at rest, departing later, turning into the aisle.
  for (int i = 0; i < 6; ++i) {
    const int a = static_cast<int>(rng.UniformInt(0, 3));
    const double ya = aisles[a];
    const double x = rng.Uniform(kX0 + 12.0, kX1 - 12.0);
    const int from_below = rng.Bernoulli(0.5) ? -1 : 1;  // slot row below (-1) or above the aisle
    const Vec2 slot(x, ya + from_below * 6.5);
    const double lane_y = ya - 1.5;  // leave eastwards
    const double fb = from_below > 0 ? 1.0 : -1.0;
    const Vec2 turn_center(x + 3.0, lane_y + fb * 3.0);
    const int p =
        AddPath(w, Concat({LinePoints(slot, Vec2(x, lane_y + fb * 3.0), 0.5),
                           ArcPoints(turn_center, 3.0, kPi, fb > 0 ? 1.5 * kPi : 0.5 * kPi, 0.3),
                           LinePoints(Vec2(x + 3.0, lane_y), Vec2(kX1 + 20.0, lane_y), 1.0)}));
    Agent car = w.MakeAgent(AgentClass::kCar, p, rng.Uniform(3.0, 5.0));
    car.depart_time_s =
        rng.Uniform(30.0, 90.0);  // warm-up is 30 s: departures fall in the recording
    w.AddAgent(std::move(car));
  }
  // Pedestrians: from the far rows to the entrance and back, crossing aisles.
  for (int i = 0; i < 8; ++i) {
    const double x = rng.Uniform(kX0 + 10.0, kX1 - 10.0);
    const double y0 = rows[rng.UniformInt(0, 3)] + rng.Uniform(-1.0, 1.0);
    const Vec2 entrance(rng.Uniform(-15.0, 15.0), 45.0);
    const int to = AddPath(w, LinePoints(Vec2(x, y0), entrance, 0.5));
    const int from = AddPath(w, LinePoints(entrance, Vec2(x + rng.Uniform(-10.0, 10.0), y0), 0.5));
    AddSpawner(w, to, AgentClass::kPedestrian, 0.015, 1.0, 1.5);
    AddSpawner(w, from, AgentClass::kPedestrian, 0.015, 1.0, 1.5);
  }
  AddStandingPedestrians(w, Vec2(-20.0, 40.0), Vec2(20.0, 44.0), 5);
  // Ego: along an aisle, left turn at the end into the next aisle, back the other way.
  const int a = static_cast<int>(rng.UniformInt(0, 2));
  const double y1 = aisles[a] - 1.5, y2 = aisles[a + 1] + 1.5;
  const double xt = kX1 + 8.0, r = 0.5 * (y2 - y1);
  const int ego_path =
      AddPath(w, Concat({LinePoints(Vec2(kX0 - 10.0, y1), Vec2(xt, y1), 1.0),
                         ArcPoints(Vec2(xt, y1 + r), r, -kPi / 2.0, kPi / 2.0, 0.5),
                         LinePoints(Vec2(xt, y2), Vec2(kX0 - 10.0, y2), 1.0)}));
  SetEgo(w, ego_path, rng.Uniform(3.5, 5.5), rng.Uniform(0.0, 20.0));
  return w;
}

}  // namespace dog::sim
