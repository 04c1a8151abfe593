// A 360-degree scanning 2-D lidar on the ego vehicle, ray cast against the world with correct
// occlusion (nearest return per beam). Imperfections: Gaussian range noise, dropouts (no return),
// porous vegetation/curbs whose returns flicker from scan to scan, and spurious short returns.
// The whole scan is taken at one instant (no rotation distortion). Thread-safety: Scan() is
// const apart from the caller-supplied Rng.
#ifndef DOG_SIM_SENSOR_LIDAR_H_
#define DOG_SIM_SENSOR_LIDAR_H_

#include <cstdint>
#include <vector>

#include "sim/common/rng.h"
#include "sim/scene/world.h"

namespace dog::sim {

struct LidarParams {
  int beams = 1440;           // evenly spaced over 360 degrees (0.25 deg)
  double max_range_m = 50.0;  // returns beyond are lost (no return)
  double min_range_m = 0.5;
  double range_noise_m = 0.03;   // 1-sigma Gaussian range noise
  double dropout_prob = 0.02;    // per beam: a would-be return is lost
  double spurious_prob = 0.003;  // per beam: a ghost return uniformly before the true range
  double porous_scale = 1.0;     // multiplies every porous obstacle's penetration rate
};

// One scan in the sensor's world-aligned polar frame: beam i points at angle
// yaw0 + i * 2*pi / beams (world frame, radians). range_m < 0 means "no return".
struct LidarScan {
  Vec2 origin = Vec2::Zero();  // sensor position, world metres
  double angle0_rad = 0.0;
  double angle_step_rad = 0.0;
  std::vector<float> range_m;
  // What produced each return (for diagnostics and tests): 0 none, 1 static solid, 2 porous,
  // 3 agent, 4 spurious.
  std::vector<uint8_t> source;
};

// Scans from the ego's position. Beam directions are world-aligned and start at angle 0 (the
// sensor's own rotation does not matter for a full 360-degree scan).
LidarScan ScanWorld(const World& world, const LidarParams& params, Rng& rng);

// Noise-free nearest distance along a ray to solid structure and agents (porous obstacles
// ignored), or +inf. Exposed for tests.
double TraceSolid(const World& world, const Vec2& origin, const Vec2& dir, double max_range);

}  // namespace dog::sim

#endif  // DOG_SIM_SENSOR_LIDAR_H_
