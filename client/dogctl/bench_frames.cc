#include "client/dogctl/bench_frames.h"

#include <cmath>
#include <numbers>
#include <random>

#include "absl/strings/str_cat.h"
#include "client/dogctl/frame_source.h"
#include "core/grid/grid.h"
#include "wire/grid_codec.h"

namespace dog::dogctl {

absl::StatusOr<BenchFrames> LoadBenchFrames(const std::string& path, uint64_t max_frames) {
  auto source = FrameSource::Open(path);
  if (!source.ok()) return source.status();
  BenchFrames frames;
  while (max_frames == 0 || frames.requests.size() < max_frames) {
    auto raw = source->Next();
    if (!raw.ok()) return raw.status();
    if (!raw->has_value()) break;
    v1::InferenceRequest request;
    if (!request.mutable_grid()->ParseFromString((*raw)->grid_payload)) {
      return absl::DataLossError(
          absl::StrCat(path, ": frame ", (*raw)->frame_index, ": grid record does not parse"));
    }
    frames.timestamps_us.push_back(request.grid().timestamp_us());
    frames.requests.push_back(std::move(request));
  }
  if (frames.requests.empty()) return absl::FailedPreconditionError(path + ": no frames");
  return frames;
}

BenchFrames GenerateBenchFrames(int rows, int cols, int count, uint64_t seed) {
  BenchFrames frames;
  std::mt19937_64 rng(seed);
  auto uniform = [&](double lo, double hi) {
    return lo + (hi - lo) * static_cast<double>(rng() >> 11) * 0x1p-53;
  };
  struct Vehicle {
    double row, col, vx, vy;
  };
  std::vector<Vehicle> vehicles;
  for (int k = 0; k < 10; ++k) {
    const double speed = uniform(5, 12), dir = uniform(-std::numbers::pi, std::numbers::pi);
    vehicles.push_back(
        {uniform(0, rows), uniform(0, cols), speed * std::cos(dir), speed * std::sin(dir)});
  }
  constexpr float kCell = 0.15f;
  for (int f = 0; f < count; ++f) {
    auto grid = Grid::Create({rows, cols, kCell, -0.5 * cols * kCell, 0.5 * rows * kCell});
    if (!grid.ok()) std::abort();  // rows/cols were checked by the caller
    for (float& v : grid->plane(Channel::kFreeMass)) v = 0.9f;
    auto paint = [&](int r0, int c0, int h, int w, float vx, float vy, float var) {
      for (int r = std::max(0, r0); r < std::min(rows, r0 + h); ++r) {
        for (int c = std::max(0, c0); c < std::min(cols, c0 + w); ++c) {
          grid->at(Channel::kOccMass, r, c) = 0.95f;
          grid->at(Channel::kFreeMass, r, c) = 0.0f;
          grid->at(Channel::kVelX, r, c) = vx;
          grid->at(Channel::kVelY, r, c) = vy;
          grid->at(Channel::kVarVx, r, c) = var;
          grid->at(Channel::kVarVy, r, c) = var;
        }
      }
    };
    paint(0, 0, rows, std::max(1, cols / 50), 0.05f, 0.0f, 0.1f);  // wall
    const double t = f * 0.1;
    for (const Vehicle& v : vehicles) {
      const int col = static_cast<int>(std::fmod(v.col + v.vx * t / kCell + 10 * cols, cols));
      const int row = static_cast<int>(std::fmod(v.row - v.vy * t / kCell + 10 * rows, rows));
      const bool along_x = std::abs(v.vx) >= std::abs(v.vy);
      paint(row, col, along_x ? 10 : 20, along_x ? 20 : 10, static_cast<float>(v.vx),
            static_cast<float>(v.vy), 0.1f);
    }
    grid->timestamp_us = static_cast<int64_t>(f) * 100000;
    grid->frame_index = static_cast<uint64_t>(f);
    grid->source_id = "dogctl bench (generated)";
    v1::InferenceRequest request;
    *request.mutable_grid() = wire::GridToProto(*grid);
    frames.timestamps_us.push_back(grid->timestamp_us);
    frames.requests.push_back(std::move(request));
  }
  return frames;
}

absl::Status SetPlaneDtype(PlaneDtype dtype, std::vector<v1::InferenceRequest>& requests) {
  for (std::size_t i = 0; i < requests.size(); ++i) {
    auto grid = wire::GridFromProto(requests[i].grid());
    if (!grid.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("frame ", i, ": ", grid.status().message()));
    }
    *requests[i].mutable_grid() = wire::GridToProto(*grid, dtype);
  }
  return absl::OkStatus();
}

double MeanRequestBytes(const std::vector<v1::InferenceRequest>& requests) {
  if (requests.empty()) return 0.0;
  double total = 0;
  for (const v1::InferenceRequest& r : requests) total += static_cast<double>(r.ByteSizeLong());
  return total / static_cast<double>(requests.size());
}

}  // namespace dog::dogctl
