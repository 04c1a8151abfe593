// One recording -> one dataset shard folder in the layout that training/dogtrain/data.py reads:
//   planes.npy   float16 [N, 7, H, W]  DOG channels in core/grid order
//   labels.npy   uint8   [N, H, W]     ground-truth CellClass
//   heading.npy  float16 [N, H, W]     ground-truth heading of dynamic cells (radians), else 0
//   occupied.npy uint8   [N, H, W]     1 where BetP(O) >= occupancy_threshold
//   input_c{K}_t{T}.npy uint8 [N, 3, H, W]  optional: thesis encoding K with range T, 8-bit
//                                       discretised (value k stands for k / 255)
//   meta.json    name, split, scenario, seed, frames, rows, cols, cell_size_m, ...
//   objects.json {"frames": [{"frame_index", "objects": [{"id", "class", "moving", "speed_mps",
//                "footprint_cells": [[row, col], ...]}]}]}  the ground-truth objects per frame,
//                footprints in that frame's cell coordinates (cell (r, c) centred at (r, c))
// Occupancy and encodings are computed from the float16-rounded planes, i.e. from exactly the
// numbers planes.npy holds, so that Python recomputing them from planes.npy gets the same result.
// Every file is written atomically.
#ifndef DOG_CLIENT_DOGCTL_DATASET_SHARD_H_
#define DOG_CLIENT_DOGCTL_DATASET_SHARD_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/grid/encoding.h"
#include "core/grid/grid.h"

namespace dog::dogctl {

struct ShardSpec {
  std::string recording;  // input .dogrec
  std::string folder;     // output folder (created)
  std::string name;       // recording name in meta.json / manifest.json
  std::string split;      // "train", "validation", "test", ...
  std::string scenario;   // empty: from the recording header
  bool has_seed = false;  // false: seed from the recording header
  uint64_t seed = 0;
  float occupancy_threshold = kDefaultOccupancyThreshold;
  std::vector<InputEncoding> encodings;  // discretize_8bit is forced on
};

struct ShardInfo {
  std::string name, split, scenario;
  uint64_t seed = 0;
  uint64_t frames = 0;
  int rows = 0, cols = 0;
  float cell_size_m = 0.0f;
};

// "input_c2_t20.npy" for combination 2, range 20 (the range printed as absl::StrCat does).
std::string EncodedInputFileName(const InputEncoding& encoding);

// Writes the shard. `on_frame` (may be empty) is called after every frame. FAILED_PRECONDITION
// naming the frame when a frame has no ground truth or the geometry changes within the
// recording; DATA_LOSS for corrupt input; errors of the grid decoder for invalid grids.
absl::StatusOr<ShardInfo> WriteShard(const ShardSpec& spec, const std::function<void()>& on_frame);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_DATASET_SHARD_H_
