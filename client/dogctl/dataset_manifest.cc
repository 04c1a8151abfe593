#include "client/dogctl/dataset_manifest.h"

#include <filesystem>
#include <set>

#include "absl/strings/str_cat.h"
#include "client/dogctl/output_files.h"
#include "nlohmann/json.hpp"

namespace dog::dogctl {

using nlohmann::json;

absl::StatusOr<std::string> TrainingSplitName(std::string_view split, std::string_view field) {
  if (split == "train" || split == "test") return std::string(split);
  if (split == "val" || split == "validation") return std::string("validation");
  return absl::InvalidArgumentError(absl::StrCat(std::string(field),
                                                 ": expected train, val, validation or test, got '",
                                                 std::string(split), "'"));
}

absl::StatusOr<std::vector<DatasetInput>> ParseSimManifest(std::string_view text,
                                                           const std::string& manifest_path) {
  const json doc = json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded() || !doc.is_object()) {
    return absl::InvalidArgumentError(absl::StrCat(manifest_path, ": not a JSON object"));
  }
  const auto recordings = doc.find("recordings");
  if (recordings == doc.end() || !recordings->is_array()) {
    return absl::InvalidArgumentError(
        absl::StrCat(manifest_path, ": recordings: expected an array of recordings"));
  }
  const std::filesystem::path base = std::filesystem::path(manifest_path).parent_path();
  std::vector<DatasetInput> inputs;
  std::set<std::string> names;
  for (std::size_t i = 0; i < recordings->size(); ++i) {
    const json& r = (*recordings)[i];
    const std::string field = absl::StrCat(manifest_path, ": recordings[", i, "]");
    if (!r.is_object()) return absl::InvalidArgumentError(field + ": expected an object");
    auto string_of = [&](const char* key) -> absl::StatusOr<std::string> {
      const auto it = r.find(key);
      if (it == r.end() || !it->is_string() || it->get_ref<const std::string&>().empty()) {
        return absl::InvalidArgumentError(
            absl::StrCat(field, ".", key, ": expected a non-empty string"));
      }
      return it->get<std::string>();
    };
    auto file = string_of("file");
    if (!file.ok()) return file.status();
    auto split = string_of("split");
    if (!split.ok()) return split.status();
    auto training_split = TrainingSplitName(*split, field + ".split");
    if (!training_split.ok()) return training_split.status();
    DatasetInput input;
    input.path = (base / *file).string();
    input.name = FileStem(*file);
    input.split = *training_split;
    if (const auto it = r.find("scenario"); it != r.end() && it->is_string()) {
      input.scenario = it->get<std::string>();
    }
    if (const auto it = r.find("seed"); it != r.end()) {
      if (!it->is_number_unsigned()) {
        return absl::InvalidArgumentError(field + ".seed: expected an integer >= 0");
      }
      input.has_seed = true;
      input.seed = it->get<uint64_t>();
    }
    if (!names.insert(input.name).second) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ".file: a second recording named '", input.name, "'"));
    }
    inputs.push_back(std::move(input));
  }
  if (inputs.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(manifest_path, ": recordings: empty"));
  }
  return inputs;
}

absl::StatusOr<std::vector<DatasetInput>> InputsFromPaths(const std::vector<std::string>& paths,
                                                          const std::string& split) {
  std::vector<DatasetInput> inputs;
  std::set<std::string> names;
  for (const std::string& path : paths) {
    DatasetInput input;
    input.path = path;
    input.name = FileStem(path);
    input.split = split;
    if (!names.insert(input.name).second) {
      return absl::InvalidArgumentError(absl::StrCat(
          "RECORDINGS: two recordings named '", input.name, "' (names come from the file names)"));
    }
    inputs.push_back(std::move(input));
  }
  return inputs;
}

std::string DatasetManifestJson(const std::vector<ShardInfo>& shards,
                                const std::vector<InputEncoding>& encodings,
                                float occupancy_threshold, const std::string& source_manifest) {
  json recordings = json::array();
  for (const ShardInfo& s : shards) {
    recordings.push_back({{"name", s.name},
                          {"split", s.split},
                          {"scenario", s.scenario},
                          {"seed", s.seed},
                          {"frames", s.frames},
                          {"rows", s.rows},
                          {"cols", s.cols}});
  }
  json enc = json::array();
  for (const InputEncoding& e : encodings) {
    enc.push_back({{"combination", e.combination},
                   {"range_t", ShortestDouble(e.range_t)},
                   {"file", EncodedInputFileName(e)}});
  }
  const json doc = {{"format", "dogctl-dataset"},
                    {"version", 1},
                    {"occupancy_threshold", ShortestDouble(occupancy_threshold)},
                    {"source_manifest", source_manifest},
                    {"encodings", enc},
                    {"recordings", recordings}};
  return doc.dump(2) + "\n";
}

}  // namespace dog::dogctl
