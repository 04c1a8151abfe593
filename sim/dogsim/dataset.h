// A versioned dataset of simulator recordings, split into train / validation / test by whole
// recordings (thesis §4.1.3: never by random frames). Every scenario family appears in every
// split, each split with its own seeds (so its own layouts, traffic and ego manoeuvres); no seed
// is shared between splits. A manifest (manifest.json) lists every recording with its split,
// scenario, seed, frame count, size and CRC-32, and the simulator parameters.
#ifndef DOG_SIM_DOGSIM_DATASET_H_
#define DOG_SIM_DOGSIM_DATASET_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/grid/plane_codec.h"
#include "sim/simulator.h"

namespace dog::sim {

inline constexpr int kDatasetFormatVersion = 1;

struct DatasetOptions {
  std::string out_dir;
  std::vector<std::string> scenarios;  // empty: every family
  int train_seeds = 4;                 // recordings per family and split
  int val_seeds = 1;
  int test_seeds = 1;
  int frames = 150;  // per recording
  uint64_t base_seed = 1;
  SimulatorConfig base;  // scenario and seed are set per recording
  // Plane dtype of the recordings: FLOAT16 halves the size (12 -> 6 MiB per 600 x 600 frame)
  // and keeps masses within 5e-4, inside the grid validator's tolerance.
  PlaneDtype dtype = PlaneDtype::kFloat16;
};

struct DatasetEntry {
  std::string split;  // "train", "val", "test"
  std::string scenario;
  uint64_t seed = 0;
  std::string file;  // relative to out_dir, e.g. "train/arterial-s100001.dogrec"
};

// The recordings of a dataset. Seeds: base_seed + 1'000'000 * split + 1'000 * family + k, so
// splits never share a seed (for fewer than 1000 seeds per family and 1000 families).
// INVALID_ARGUMENT for unknown scenarios or counts outside [0, 999].
absl::StatusOr<std::vector<DatasetEntry>> PlanDataset(const DatasetOptions& options);

// CRC-32 (zlib) of a file's bytes.
absl::StatusOr<uint32_t> FileCrc32(const std::string& path);

// Generates every planned recording and writes manifest.json. `progress` (may be empty) is
// called after each frame with (recording index, recordings, frame, frames).
absl::Status WriteDataset(const DatasetOptions& options,
                          const std::function<void(int, int, int, int)>& progress);

// Generates one recording: `frames` frames of `config` into `path`.
// `progress` (may be empty) gets (frame, frames, frames per second).
absl::Status GenerateRecording(const SimulatorConfig& config, int frames, const std::string& path,
                               const std::function<void(int, int, double)>& progress,
                               PlaneDtype dtype = PlaneDtype::kFloat32);

}  // namespace dog::sim

#endif  // DOG_SIM_DOGSIM_DATASET_H_
