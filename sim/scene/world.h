// The simulated world: static structure, traffic lights, paths, agents (cars, trucks, cyclists,
// pedestrians) and the ego vehicle. Units: metres, seconds, radians; world frame as in
// geometry.h. Deterministic: Step() draws from the world's own Rng only. Not thread-safe.
#ifndef DOG_SIM_SCENE_WORLD_H_
#define DOG_SIM_SCENE_WORLD_H_

#include <cstdint>
#include <string>
#include <vector>

#include "sim/common/rng.h"
#include "sim/scene/geometry.h"

namespace dog::sim {

// Kinds of static structure. Solid kinds stop every beam; vegetation and curbs are "porous":
// a beam inside them returns after an exponentially distributed depth (rate penetration_per_m),
// or passes through — so their returns flicker from scan to scan.
enum class StaticKind : uint8_t { kBuilding, kWall, kPole, kVegetation, kCurb };

struct StaticObstacle {
  Polygon polygon;
  StaticKind kind = StaticKind::kBuilding;
  double penetration_per_m = 0.0;  // 0: solid
  Bounds bounds;
};

// Numerically identical to dog.v1.ObjectClass.
enum class AgentClass : uint8_t { kCar = 1, kTruck = 2, kCyclist = 3, kPedestrian = 4 };
const char* AgentClassName(AgentClass c);

// A fixed-cycle signal: green during [green_start_s, green_start_s + green_s) of every cycle.
struct TrafficLight {
  double cycle_s = 60.0;
  double green_start_s = 0.0;
  double green_s = 25.0;
  bool IsGreen(double t) const;
};

// A polyline an agent follows, parameterised by arc length s.
class Path {
 public:
  Path() = default;
  explicit Path(std::vector<Vec2> points);
  double length() const { return s_.empty() ? 0.0 : s_.back(); }
  Vec2 PositionAt(double s) const;
  double HeadingAt(double s) const;  // tangent direction, radians
  const std::vector<Vec2>& points() const { return points_; }

  // Stop lines along the path: the agent stops before `s` while `light` is red (light >= 0), or
  // until it has waited `wait_s` there (light < 0: an unsignalised stop, e.g. a crossing curb).
  struct Stop {
    double s = 0.0;
    int light = -1;
    double wait_s = 0.0;
  };
  std::vector<Stop> stops;

 private:
  size_t SegmentAt(double s) const;
  std::vector<Vec2> points_;
  std::vector<double> s_;
};

// Longitudinal behaviour (Intelligent Driver Model) parameters.
struct DriverParams {
  double desired_speed_mps = 13.9;
  double max_accel_mps2 = 1.5;
  double comfort_decel_mps2 = 2.0;
  double time_headway_s = 1.2;
  double min_gap_m = 2.0;
};

struct Agent {
  uint32_t id = 0;
  AgentClass cls = AgentClass::kCar;
  double length_m = 4.5;
  double width_m = 1.8;
  int path = -1;   // index into World::paths; -1: parked / standing forever
  double s = 0.0;  // arc length along the path
  double speed_mps = 0.0;
  double depart_time_s = 0.0;  // stays at rest until then (start from rest)
  DriverParams driver;
  // Runtime state.
  Pose2 pose;
  Vec2 velocity = Vec2::Zero();
  int next_stop = 0;      // index of the next stop on the path
  double waited_s = 0.0;  // time waited at the current unsignalised stop
  bool done = false;      // reached the path end; removed at the next step

  Polygon Footprint() const { return BoxCorners(pose.position, pose.yaw_rad, length_m, width_m); }
};

// Spawns agents at the start of a path as a Poisson process.
struct Spawner {
  int path = -1;
  double rate_per_s = 0.1;
  AgentClass cls = AgentClass::kCar;
  double truck_fraction = 0.0;  // cars only: fraction spawned as trucks
  double speed_min_mps = 10.0;
  double speed_max_mps = 15.0;
  double next_time_s = 0.0;
};

class World {
 public:
  explicit World(uint64_t seed) : rng_(seed) {}

  std::vector<StaticObstacle> statics;
  std::vector<TrafficLight> lights;
  std::vector<Path> paths;
  std::vector<Spawner> spawners;
  std::vector<Agent> agents;  // not the ego
  Agent ego;                  // follows ego.path; ego.id == 0

  double time_s() const { return time_s_; }

  // While false (scene warm-up) the ego neither moves nor takes part in car following.
  bool ego_active() const { return ego_active_; }
  void set_ego_active(bool active) { ego_active_ = active; }
  // Removes agents whose footprint comes within `clearance_m` of the ego (used when the ego is
  // inserted into traffic after the warm-up).
  void ClearAroundEgo(double clearance_m);

  // Adds a static obstacle (computes its bounds).
  void AddStatic(Polygon polygon, StaticKind kind, double penetration_per_m = 0.0);
  // Adds an agent with a fresh id (>= 1) and places it on its path; returns the id.
  uint32_t AddAgent(Agent agent);
  // Body dimensions and driver parameters typical of a class (randomised with the world rng).
  Agent MakeAgent(AgentClass cls, int path, double desired_speed_mps);

  // Places agents along every spawner's path as if it had been running for a long time
  // (exponential spacing with mean speed / rate), so slow traffic such as pedestrians is present
  // everywhere from the start.
  void PrefillSpawners();

  // Advances every agent and the ego by dt seconds: IDM car following (leaders found
  // geometrically in a corridor ahead), stops at red lights and unsignalised stops, spawning and
  // removal at path ends.
  void Step(double dt);

  Rng& rng() { return rng_; }

 private:
  void Advance(Agent& a, double dt, const std::vector<const Agent*>& all);
  double LeaderGap(const Agent& a, const std::vector<const Agent*>& all,
                   double* leader_speed) const;
  void Place(Agent& a) const;
  void Spawn();

  Rng rng_;
  double time_s_ = 0.0;
  uint32_t next_id_ = 1;
  bool ego_active_ = true;
};

}  // namespace dog::sim

#endif  // DOG_SIM_SCENE_WORLD_H_
