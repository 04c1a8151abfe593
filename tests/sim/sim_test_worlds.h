// Small hand-built worlds for the simulator tests.
#ifndef DOG_TESTS_SIM_SIM_TEST_WORLDS_H_
#define DOG_TESTS_SIM_SIM_TEST_WORLDS_H_

#include "sim/scene/scenario_builder.h"
#include "sim/simulator.h"

namespace dog::sim::testing {

// An empty world with a parked ego at the origin (path -1: it never moves).
inline World EmptyWorld(uint64_t seed = 7) {
  World w(seed);
  w.ego = w.MakeAgent(AgentClass::kCar, -1, 0.0);
  w.ego.id = 0;
  w.ego.pose.position = Vec2(0.0, 0.0);
  w.ego.pose.yaw_rad = 0.0;
  return w;
}

// A noise-free, clutter-free sensor and a small, fast filter.
inline SimulatorConfig SmallConfig(int cells = 160) {
  SimulatorConfig c;
  c.rows = cells;
  c.cols = cells;
  c.cell_size_m = 0.15f;
  c.threads = 2;
  c.filter_warmup_frames = 0;
  c.lidar.beams = 1440;
  c.lidar.range_noise_m = 0.0;
  c.lidar.dropout_prob = 0.0;
  c.lidar.spurious_prob = 0.0;
  c.filter.persistent_particles = 200'000;
  c.filter.newborn_particles = 20'000;
  return c;
}

}  // namespace dog::sim::testing

#endif  // DOG_TESTS_SIM_SIM_TEST_WORLDS_H_
