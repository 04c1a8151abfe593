#include "sim/simulator.h"

#include <chrono>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "sim/scene/scenarios.h"

namespace dog::sim {
namespace {

constexpr uint64_t kPurposeSensor = 10, kPurposeFilter = 20;

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

absl::Status CheckSimulatorConfig(const SimulatorConfig& c) {
  auto bad = [](const char* field, double v, const char* expected) {
    return absl::InvalidArgumentError(
        absl::StrCat("simulator config ", field, " = ", v, "; expected ", expected));
  };
  if (c.rows < 8 || c.rows > kMaxGridDim) return bad("rows", c.rows, "in [8, 4096]");
  if (c.cols < 8 || c.cols > kMaxGridDim) return bad("cols", c.cols, "in [8, 4096]");
  if (!(c.cell_size_m >= 0.01f && c.cell_size_m <= 5.0f)) {
    return bad("cell_size_m", c.cell_size_m, "in [0.01, 5]");
  }
  if (!(c.dt_s > 0.0 && c.dt_s <= 1.0)) return bad("dt_s", c.dt_s, "in (0, 1]");
  if (!(c.scene_warmup_s >= 0.0 && c.scene_warmup_s <= 600.0)) {
    return bad("scene_warmup_s", c.scene_warmup_s, "in [0, 600]");
  }
  if (c.filter_warmup_frames < 0 || c.filter_warmup_frames > 10000) {
    return bad("filter_warmup_frames", c.filter_warmup_frames, "in [0, 10000]");
  }
  if (c.lidar.beams < 16 || c.lidar.beams > 100000) {
    return bad("lidar.beams", c.lidar.beams, "in [16, 100000]");
  }
  if (!(c.lidar.max_range_m > c.lidar.min_range_m && c.lidar.min_range_m >= 0.0)) {
    return bad("lidar.max_range_m", c.lidar.max_range_m, "> lidar.min_range_m >= 0");
  }
  for (const auto& [name, v] :
       {std::pair<const char*, double>{"lidar.dropout_prob", c.lidar.dropout_prob},
        {"lidar.spurious_prob", c.lidar.spurious_prob}}) {
    if (!(v >= 0.0 && v <= 1.0)) return bad(name, v, "in [0, 1]");
  }
  if (!(c.lidar.range_noise_m >= 0.0) || !(c.lidar.porous_scale > 0.0)) {
    return bad("lidar.range_noise_m / porous_scale", c.lidar.range_noise_m, ">= 0 / > 0");
  }
  if (!(c.ism.p_occ > 0.0f && c.ism.p_occ <= 1.0f && c.ism.p_free >= 0.0f && c.ism.p_free <= 1.0f &&
        c.ism.hit_sigma_m > 0.0f)) {
    return bad("ism.p_occ", c.ism.p_occ, "p_occ in (0, 1], p_free in [0, 1], hit_sigma_m > 0");
  }
  return CheckDogFilterParams(c.filter);
}

std::map<std::string, std::string> ConfigParameters(const SimulatorConfig& c) {
  auto f = [](double v) { return absl::StrFormat("%.6g", v); };
  return {
      {"scenario", c.scenario},
      {"seed", absl::StrCat(c.seed)},
      {"grid.rows", absl::StrCat(c.rows)},
      {"grid.cols", absl::StrCat(c.cols)},
      {"grid.cell_size_m", f(c.cell_size_m)},
      {"dt_s", f(c.dt_s)},
      {"scene_warmup_s", f(c.scene_warmup_s)},
      {"filter_warmup_frames", absl::StrCat(c.filter_warmup_frames)},
      {"lidar.beams", absl::StrCat(c.lidar.beams)},
      {"lidar.max_range_m", f(c.lidar.max_range_m)},
      {"lidar.range_noise_m", f(c.lidar.range_noise_m)},
      {"lidar.dropout_prob", f(c.lidar.dropout_prob)},
      {"lidar.spurious_prob", f(c.lidar.spurious_prob)},
      {"lidar.porous_scale", f(c.lidar.porous_scale)},
      {"ism.p_occ", f(c.ism.p_occ)},
      {"ism.p_free", f(c.ism.p_free)},
      {"ism.hit_sigma_m", f(c.ism.hit_sigma_m)},
      {"ism.no_return_free_range_m", f(c.ism.no_return_free_range_m)},
      {"filter.persistent_particles", absl::StrCat(c.filter.persistent_particles)},
      {"filter.newborn_particles", absl::StrCat(c.filter.newborn_particles)},
      {"filter.persistence_prob", f(c.filter.persistence_prob)},
      {"filter.birth_prob", f(c.filter.birth_prob)},
      {"filter.process_noise_position_m", f(c.filter.process_noise_position_m)},
      {"filter.process_noise_velocity_mps", f(c.filter.process_noise_velocity_mps)},
      {"filter.birth_velocity_std_mps", f(c.filter.birth_velocity_std_mps)},
      {"filter.freespace_discount", f(c.filter.freespace_discount)},
      {"truth.dynamic_speed_mps", f(c.truth.dynamic_speed_mps)},
      {"truth.footprint_margin_m", f(c.truth.footprint_margin_m)},
      {"truth.occupancy_threshold", f(c.truth.occupancy_threshold)},
  };
}

absl::StatusOr<std::unique_ptr<Simulator>> Simulator::Create(const SimulatorConfig& config) {
  if (absl::Status s = CheckSimulatorConfig(config); !s.ok()) return s;
  absl::StatusOr<World> world = MakeScenario(config.scenario, config.seed);
  if (!world.ok()) return world.status();
  // Scene warm-up: traffic fills the roads before the ego joins.
  world->PrefillSpawners();
  const int steps = static_cast<int>(std::lround(config.scene_warmup_s / config.dt_s));
  for (int i = 0; i < steps; ++i) world->Step(config.dt_s);
  world->ClearAroundEgo(6.0);
  world->set_ego_active(true);
  return CreateWithWorld(config, *std::move(world));
}

absl::StatusOr<std::unique_ptr<Simulator>> Simulator::CreateWithWorld(const SimulatorConfig& config,
                                                                      World world) {
  if (absl::Status s = CheckSimulatorConfig(config); !s.ok()) return s;
  world.set_ego_active(true);
  GridGeometry g;
  g.rows = config.rows;
  g.cols = config.cols;
  g.cell_size_m = config.cell_size_m;
  absl::StatusOr<Grid> grid = Grid::Create(g);
  if (!grid.ok()) return grid.status();
  auto sim = std::make_unique<Simulator>(Key{}, config, std::move(world), *std::move(grid));
  if (absl::Status s = sim->Init(); !s.ok()) return s;
  return sim;
}

Simulator::Simulator(Key, const SimulatorConfig& config, World world, Grid grid)
    : config_(config),
      world_(std::move(world)),
      sensor_rng_(StreamKey(config.seed, kPurposeSensor, 0)),
      scratch_(std::move(grid)) {}

absl::Status Simulator::Init() {
  pool_ = std::make_unique<ThreadPool>(config_.threads);
  DogFilterParams fp = config_.filter;
  fp.seed = StreamKey(config_.seed, kPurposeFilter, 0);
  config_.ism.max_range_m = static_cast<float>(config_.lidar.max_range_m);
  absl::StatusOr<std::unique_ptr<ParticleDogFilter>> filter =
      ParticleDogFilter::Create(fp, GeometryAt(world_.ego.pose.position), pool_.get());
  if (!filter.ok()) return filter.status();
  filter_ = *std::move(filter);
  return absl::OkStatus();
}

GridGeometry Simulator::GeometryAt(const Vec2& center) const {
  GridGeometry g;
  g.rows = config_.rows;
  g.cols = config_.cols;
  g.cell_size_m = config_.cell_size_m;
  const double cs = config_.cell_size_m;
  // Whole-cell placement: the centre lies within half a cell of the grid centre.
  g.origin_x_m = (std::round(center.x() / cs) - config_.cols / 2) * cs;
  g.origin_y_m = (std::round(center.y() / cs) + config_.rows / 2) * cs;
  return g;
}

absl::Status Simulator::StepOnce(SimFrame* frame, bool emit) {
  SimStageTimes& tm = frame->times;
  auto t = std::chrono::steady_clock::now();
  if (!first_step_) world_.Step(config_.dt_s);
  first_step_ = false;
  tm.world_ms = MsSince(t);

  t = std::chrono::steady_clock::now();
  frame->scan = ScanWorld(world_, config_.lidar, sensor_rng_);
  tm.raycast_ms = MsSince(t);

  t = std::chrono::steady_clock::now();
  frame->measurement = BuildMeasurementGrid(frame->scan, GeometryAt(world_.ego.pose.position),
                                            config_.ism, pool_.get());
  tm.measurement_ms = MsSince(t);

  Grid& grid = emit ? frame->grid : scratch_;
  if (absl::Status s = filter_->Step(frame->measurement, config_.dt_s, &grid, &tm.filter);
      !s.ok()) {
    return s;
  }
  if (!emit) return absl::OkStatus();
  grid.frame_index = next_frame_;
  grid.timestamp_us = static_cast<int64_t>(std::llround(next_frame_ * config_.dt_s * 1e6));
  grid.source_id = absl::StrCat("dogsim/", config_.scenario, "/", config_.seed);
  grid.ego = EgoPose{world_.ego.pose.position.x(), world_.ego.pose.position.y(),
                     WrapAngle(world_.ego.pose.yaw_rad)};
  t = std::chrono::steady_clock::now();
  frame->truth = ComputeGroundTruth(world_, grid, config_.truth);
  tm.truth_ms = MsSince(t);
  ++next_frame_;
  return absl::OkStatus();
}

absl::Status Simulator::Next(SimFrame* frame) {
  if (!warmed_up_) {
    warmed_up_ = true;
    for (int i = 0; i < config_.filter_warmup_frames; ++i) {
      if (absl::Status s = StepOnce(frame, /*emit=*/false); !s.ok()) return s;
    }
  }
  return StepOnce(frame, /*emit=*/true);
}

}  // namespace dog::sim
