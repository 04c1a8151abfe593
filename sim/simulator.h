// The DOG simulator: a world (scenario family + seed), the ego's lidar, the inverse sensor model,
// the particle-filter DOG and the ground truth, advanced one frame per Next(). Deterministic: the
// same config (and world) gives the same frames bit for bit, whatever the thread count.
// Not thread-safe; internally multi-threaded through its own pool.
#ifndef DOG_SIM_SIMULATOR_H_
#define DOG_SIM_SIMULATOR_H_

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>

#include "absl/status/statusor.h"
#include "core/grid/grid.h"
#include "sim/common/thread_pool.h"
#include "sim/filter/particle_filter.h"
#include "sim/scene/world.h"
#include "sim/sensor/inverse_sensor_model.h"
#include "sim/sensor/lidar.h"
#include "sim/truth/ground_truth.h"

namespace dog::sim {

struct SimulatorConfig {
  std::string scenario = "arterial";
  uint64_t seed = 1;
  int rows = 600;
  int cols = 600;
  float cell_size_m = 0.15f;
  double dt_s = 0.1;              // frame period (10 Hz sensor)
  double scene_warmup_s = 30.0;   // traffic runs this long before the ego joins
  int filter_warmup_frames = 10;  // DOG frames computed but not emitted (filter convergence)
  int threads = 0;                // <= 0: hardware concurrency
  LidarParams lidar;
  InverseSensorParams ism;
  DogFilterParams filter;  // filter.seed is derived from `seed`
  TruthParams truth;
};

// INVALID_ARGUMENT naming the field for out-of-range values (geometry, dt, warm-ups, lidar).
absl::Status CheckSimulatorConfig(const SimulatorConfig& config);

// All settings as flat key/value strings (recorded in recording headers and manifests).
std::map<std::string, std::string> ConfigParameters(const SimulatorConfig& config);

struct SimStageTimes {
  double world_ms = 0.0;
  double raycast_ms = 0.0;
  double measurement_ms = 0.0;
  DogStageTimes filter;
  double truth_ms = 0.0;
  double total_ms() const {
    return world_ms + raycast_ms + measurement_ms + filter.total_ms() + truth_ms;
  }
};

struct SimFrame {
  explicit SimFrame(Grid g) : grid(std::move(g)) {}
  Grid grid;
  GroundTruthFrame truth;
  MeasurementGrid measurement;
  LidarScan scan;
  SimStageTimes times;
};

class Simulator {
  struct Key {
    explicit Key() = default;
  };

 public:
  // Builds the scenario world (NOT_FOUND for an unknown family) and runs the scene warm-up.
  static absl::StatusOr<std::unique_ptr<Simulator>> Create(const SimulatorConfig& config);
  // Uses a caller-built world as is (tests): no scene warm-up, the ego is activated.
  static absl::StatusOr<std::unique_ptr<Simulator>> CreateWithWorld(const SimulatorConfig& config,
                                                                    World world);
  Simulator(Key, const SimulatorConfig& config, World world, Grid grid);

  // A frame whose grid has this simulator's geometry (to pass to Next()).
  SimFrame NewFrame() const { return SimFrame(scratch_); }

  // Advances one frame and fills `frame`. The first call also runs the filter warm-up frames.
  // Frames are numbered from 0 after the warm-up; timestamp_us = frame_index * dt.
  absl::Status Next(SimFrame* frame);

  const World& world() const { return world_; }
  const SimulatorConfig& config() const { return config_; }
  const ParticleDogFilter& filter() const { return *filter_; }
  // The grid geometry centred (to whole cells) on a world position.
  GridGeometry GeometryAt(const Vec2& center) const;

 private:
  absl::Status Init();
  absl::Status StepOnce(SimFrame* frame, bool emit);

  SimulatorConfig config_;
  World world_;
  std::unique_ptr<ThreadPool> pool_;
  std::unique_ptr<ParticleDogFilter> filter_;
  Rng sensor_rng_;
  Grid scratch_;
  bool warmed_up_ = false;
  bool first_step_ = true;
  uint64_t next_frame_ = 0;
};

}  // namespace dog::sim

#endif  // DOG_SIM_SIMULATOR_H_
