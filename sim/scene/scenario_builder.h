// Helpers that scenario families use to lay out roads, structure, parked vehicles and traffic.
// All positions in world metres; every random choice draws from the world's rng, so a layout is
// a pure function of the seed.
#ifndef DOG_SIM_SCENE_SCENARIO_BUILDER_H_
#define DOG_SIM_SCENE_SCENARIO_BUILDER_H_

#include <vector>

#include "sim/scene/world.h"

namespace dog::sim {

// Points from a to b every `step` metres (both ends included).
std::vector<Vec2> LinePoints(const Vec2& a, const Vec2& b, double step = 2.0);
// Arc around `center` from angle a0 to a1 (radians, either direction), every `step` metres.
std::vector<Vec2> ArcPoints(const Vec2& center, double radius, double a0, double a1,
                            double step = 0.5);
// Concatenates point lists, dropping duplicated joints.
std::vector<Vec2> Concat(std::initializer_list<std::vector<Vec2>> parts);

// Adds a path and returns its index.
int AddPath(World& w, std::vector<Vec2> points);
// Adds a stop line at the point of the path closest to `at`.
void AddStop(World& w, int path, const Vec2& at, int light, double wait_s = 0.0);

// A row of buildings along x in [x0, x1]: facade at y = face_y, extending `depth` metres away
// from the road (side = +1: towards +y, -1: towards -y). Random lengths and gaps; no building
// overlaps any of the `keep_clear` x-intervals.
void AddBuildingRow(World& w, double x0, double x1, double face_y, int side, double depth,
                    double gap_prob, const std::vector<std::pair<double, double>>& keep_clear = {});
// The same along y (facade at x = face_x; side = +1 towards +x).
void AddBuildingColumn(World& w, double y0, double y1, double face_x, int side, double depth,
                       double gap_prob,
                       const std::vector<std::pair<double, double>>& keep_clear = {});
// Trees (porous octagons) every ~spacing metres along the segment a-b.
void AddTreeRow(World& w, const Vec2& a, const Vec2& b, double spacing, double r_min, double r_max,
                double skip_prob);
// Poles (0.3 m squares) every spacing metres along a-b.
void AddPoleRow(World& w, const Vec2& a, const Vec2& b, double spacing);
// A porous hedge (rectangle) with the given penetration rate.
void AddHedge(World& w, const Vec2& center, double yaw, double length, double width,
              double penetration_per_m = 1.2);
// A solid wall segment of the given thickness.
void AddWall(World& w, const Vec2& a, const Vec2& b, double thickness = 0.3);
// Parked cars in slots spaced `pitch` metres along a-b, each present with probability
// `occupancy`, oriented at `yaw` (parallel parking: yaw along the row; perpendicular: across).
void AddParkedRow(World& w, const Vec2& a, const Vec2& b, double pitch, double yaw,
                  double occupancy);
// Standing (non-moving) pedestrians scattered in the rectangle.
void AddStandingPedestrians(World& w, const Vec2& min, const Vec2& max, int count);
// A Poisson spawner at the start of `path`.
void AddSpawner(World& w, int path, AgentClass cls, double rate_per_s, double v_min, double v_max,
                double truck_fraction = 0.0);
// Places the ego on `path` with the given desired speed.
void SetEgo(World& w, int path, double desired_speed_mps, double s0 = 0.0);

}  // namespace dog::sim

#endif  // DOG_SIM_SCENE_SCENARIO_BUILDER_H_
