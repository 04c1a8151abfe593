// The inputs of dogctl dataset: the simulator's dataset manifest (dogsim dataset, see
// sim/dogsim/dataset.h: {"format": "dogsim-dataset", "recordings": [{"file", "split",
// "scenario", "seed", "frames", ...}]}, files relative to the manifest's folder) or plain
// recording paths, and the output manifest.json that training/dogtrain/data.py reads.
#ifndef DOG_CLIENT_DOGCTL_DATASET_MANIFEST_H_
#define DOG_CLIENT_DOGCTL_DATASET_MANIFEST_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "client/dogctl/dataset_shard.h"

namespace dog::dogctl {

struct DatasetInput {
  std::string path;      // recording to read
  std::string name;      // shard folder and manifest name (file stem)
  std::string split;     // training split name (see TrainingSplitName)
  std::string scenario;  // empty: from the recording header
  bool has_seed = false;
  uint64_t seed = 0;
};

// The split names of training/dogtrain: "train", "validation", "test". The simulator writes
// "val" for the validation split; both spellings map to "validation". INVALID_ARGUMENT for
// anything else, naming `field`.
absl::StatusOr<std::string> TrainingSplitName(std::string_view split, std::string_view field);

// Parses a simulator manifest (its text and path, for relative files and messages).
// INVALID_ARGUMENT naming the field (e.g. "recordings[2].split") for malformed entries.
absl::StatusOr<std::vector<DatasetInput>> ParseSimManifest(std::string_view text,
                                                           const std::string& manifest_path);

// Plain recordings, all in one split. INVALID_ARGUMENT for duplicate names.
absl::StatusOr<std::vector<DatasetInput>> InputsFromPaths(const std::vector<std::string>& paths,
                                                          const std::string& split);

// manifest.json of the dataset directory.
std::string DatasetManifestJson(const std::vector<ShardInfo>& shards,
                                const std::vector<InputEncoding>& encodings,
                                float occupancy_threshold, const std::string& source_manifest);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_DATASET_MANIFEST_H_
