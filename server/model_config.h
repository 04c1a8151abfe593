// Which CNN models a server loads, and how each is scheduled (docs/serving.md, "Configuration").
// Plain data filled by server/config.cc from the YAML `models:` list, the `model-defaults.*` keys
// and the `models-dir`, `backend`, `model-scan` keys; no I/O here except ListVersions().
//
// Repository layout (Triton-like): <repository>/<name>/<version>/model.onnx, `version` a folder
// name (decimal numbers compare numerically: "10" is newer than "9"). `models-dir` is one
// repository or several separated by ':' (e.g. shipped models, then site models); a model name is
// taken from the first repository that has a folder of that name.
#ifndef DOG_SERVER_MODEL_CONFIG_H_
#define DOG_SERVER_MODEL_CONFIG_H_

#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace dog::server {

// Which devices of its backend a model runs on (`devices:` key): every visible one, or a list of
// ordinals. Each listed device holds its own copy of the weights and `sessions` sessions.
struct DevicePlacement {
  bool all = false;              // every device the backend sees (cpu: its one device)
  std::vector<int> ordinals{0};  // when !all: distinct ordinals 0..63, in the order given

  bool operator==(const DevicePlacement&) const = default;
};

// Parses a `devices` value: "all", or one or more ordinals separated by ',' (optionally in
// brackets: "[0, 1]"). INVALID_ARGUMENT naming `key` for anything else, "all" among ordinals,
// a duplicate or an ordinal outside 0..63.
absl::StatusOr<DevicePlacement> ParseDevicePlacement(absl::string_view key,
                                                     absl::string_view value);

// The ordinals `placement` means on a backend that sees `device_count` devices. INVALID_ARGUMENT
// naming `key` when an ordinal is not visible ("devices: device 2 is not visible: the cuda
// backend sees 2 devices (0..1)").
absl::StatusOr<std::vector<int>> ResolveDevices(const DevicePlacement& placement, int device_count,
                                                absl::string_view backend, absl::string_view key);

// Scheduling and placement of one model (all sessions of all its loaded versions).
struct ModelSettings {
  std::string backend;            // "auto", "cpu", "cuda"; "" = the server's `backend`
  std::string precision;          // "fp32", "tf32", "bf16", "fp16"; "" = the backend's default
  int sessions = 1;               // concurrent engine sessions (one thread each), 1..64
  int max_batch = 4;              // frames per engine call, 1..256
  int max_queue_delay_us = 1000;  // longest wait for a batch to fill, 0..1000000 us
  // A frame that finds its model idle (nothing computing, no other frame arriving) also waits
  // max_queue_delay_us for company; false: it runs at once (batcher.h).
  bool wait_when_idle = false;
  int queue_size = 64;      // frames waiting for a session; beyond: UNAVAILABLE, 1..100000
  DevicePlacement devices;  // `sessions` sessions on each of these devices

  bool operator==(const ModelSettings&) const = default;
};

// One entry of the `models:` list. Unset overrides take `model-defaults`.
struct ModelSpec {
  std::string name;  // folder under models-dir; also the served model name
  // Versions to serve: empty = the newest version found ("latest"); all_versions = every one.
  std::vector<std::string> versions;
  bool all_versions = false;
  // A missing folder (or no version in it) is a log line, not a failure.
  bool optional = false;
  std::optional<std::string> backend;
  std::optional<std::string> precision;
  std::optional<int> sessions;
  std::optional<int> max_batch;
  std::optional<int> max_queue_delay_us;
  std::optional<bool> wait_when_idle;
  std::optional<int> queue_size;
  std::optional<DevicePlacement> devices;

  bool operator==(const ModelSpec&) const = default;
};

// The settings of `spec` with its unset fields taken from `defaults`.
ModelSettings EffectiveSettings(const ModelSettings& defaults, const ModelSpec& spec);

// INVALID_ARGUMENT naming `key_prefix` + the key when a value is out of range.
absl::Status CheckModelSettings(const ModelSettings& settings, absl::string_view key_prefix);

// INVALID_ARGUMENT for an empty or unsafe name ("/", "..", leading "."), duplicate names, bad
// versions or out-of-range overrides; messages name "models[i].key".
absl::Status CheckModelSpecs(const std::vector<ModelSpec>& specs);

// True for a name usable as a folder and a metrics label: [A-Za-z0-9_.-], not starting with '.',
// at most 128 characters.
bool IsSafeModelName(absl::string_view name);

// Parses one `models:` entry given as key/value text pairs (the YAML reader flattens each entry
// to (key, scalar) pairs; `versions` may repeat, once per list element, or be "latest"/"all";
// a `devices` list arrives joined with ',').
// INVALID_ARGUMENT naming "models[index].key" for unknown keys and bad values.
absl::StatusOr<ModelSpec> ParseModelSpec(
    int index, const std::vector<std::pair<std::string, std::string>>& entries);

// Setter of a `model-defaults.KEY` value (KEY one of backend, precision, sessions, max-batch,
// max-queue-delay-us, wait-when-idle, queue-size, devices). NOT_FOUND for another KEY,
// INVALID_ARGUMENT for a bad value.
absl::Status SetModelSetting(absl::string_view key, absl::string_view value,
                             absl::string_view full_key, ModelSettings* settings);

// The model-settings keys, for help texts and messages.
const std::vector<std::string>& ModelSettingKeys();

// The repositories of a `models-dir` value (split at ':', empty parts dropped).
std::vector<std::string> SplitRepositories(absl::string_view models_dir);

// <repository>/<name> of the first repository holding a folder `name`; nullopt when none does.
std::optional<std::string> FindModelFolder(const std::vector<std::string>& repositories,
                                           const std::string& name);

// Version folders of `model_folder` that contain model.onnx, oldest first (VersionNewer order).
// Empty when the folder does not exist.
std::vector<std::string> ListVersions(const std::string& model_folder);

// "<size>:<mtime ns>" of a file (a reload picks up a changed model.onnx), "" when unreadable.
std::string FileStamp(const std::string& path);

// Model names (sorted, unique) of all repositories with at least one version holding model.onnx.
std::vector<std::string> ListModelNames(const std::vector<std::string>& repositories);

}  // namespace dog::server

#endif  // DOG_SERVER_MODEL_CONFIG_H_
