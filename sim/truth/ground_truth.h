// Per-frame ground truth of a simulated DOG frame (DESIGN §4, thesis §4.1.2 and §5.1).
//
// Cell classes (dog::CellLabel), on the frame's own grid:
//  - kDynamic: the DOG marks the cell occupied (pignistic BetP(O) >= occupancy_threshold) and its
//    centre lies inside the footprint, dilated by footprint_margin_m, of an agent whose speed is
//    >= dynamic_speed_mps;
//  - kStatic: the DOG marks the cell occupied and it is not dynamic (static structure, parked or
//    standing agents, slow agents, and also clutter: vegetation flicker, spurious returns, the
//    smear a moving object leaves behind — none of them is a moving object);
//  - kFreeOrUnknown: the DOG does not mark the cell occupied.
// So labels exist exactly on the cells the thesis evaluates (occupied cells, §5.1); an evaluation
// at another occupancy threshold must treat label 0 on an occupied cell as "not dynamic".
// Heading (radians, direction of motion, (-pi, pi]) is set on dynamic cells, 0 elsewhere.
// Objects: every agent (moving or not, not the ego) whose footprint overlaps the grid.
#ifndef DOG_SIM_TRUTH_GROUND_TRUTH_H_
#define DOG_SIM_TRUTH_GROUND_TRUTH_H_

#include <cstdint>
#include <vector>

#include "core/grid/grid.h"
#include "sim/scene/world.h"

namespace dog::sim {

struct TruthParams {
  double dynamic_speed_mps = 0.5;
  double footprint_margin_m = 0.3;
  float occupancy_threshold = kDefaultOccupancyThreshold;
};

struct TruthObject {
  uint32_t id = 0;
  AgentClass cls = AgentClass::kCar;
  Pose2 pose;
  double length_m = 0.0;
  double width_m = 0.0;
  Vec2 velocity = Vec2::Zero();
  Polygon footprint;  // world metres, counter-clockwise
  bool moving = false;
};

struct GroundTruthFrame {
  uint64_t frame_index = 0;
  int rows = 0;
  int cols = 0;
  std::vector<uint8_t> cell_class;  // dog::CellLabel per cell
  std::vector<float> heading;       // radians on dynamic cells, 0 elsewhere
  std::vector<TruthObject> objects;
};

GroundTruthFrame ComputeGroundTruth(const World& world, const Grid& dog, const TruthParams& params);

}  // namespace dog::sim

#endif  // DOG_SIM_TRUTH_GROUND_TRUTH_H_
