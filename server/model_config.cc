#include "server/model_config.h"

#include <algorithm>
#include <filesystem>
#include <set>
#include <system_error>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "server/model_registry.h"

namespace dog::server {
namespace {

namespace fs = std::filesystem;

absl::Status Bad(absl::string_view key, absl::string_view value, absl::string_view expected) {
  return absl::InvalidArgumentError(
      absl::StrCat(key, ": expected ", expected, ", got \"", value, "\""));
}

absl::StatusOr<int> ParseInt(absl::string_view key, absl::string_view value) {
  int v = 0;
  if (!absl::SimpleAtoi(value, &v)) return Bad(key, value, "an integer");
  return v;
}

absl::StatusOr<bool> ParseBool(absl::string_view key, absl::string_view value) {
  const std::string lower = absl::AsciiStrToLower(value);
  if (lower == "true" || lower == "yes" || lower == "1") return true;
  if (lower == "false" || lower == "no" || lower == "0") return false;
  return Bad(key, value, "true or false");
}

absl::Status CheckRange(absl::string_view key, int value, int lo, int hi) {
  if (value < lo || value > hi) {
    return absl::InvalidArgumentError(
        absl::StrCat(key, ": expected ", lo, "..", hi, ", got ", value));
  }
  return absl::OkStatus();
}

absl::Status CheckBackendName(absl::string_view key, absl::string_view value) {
  if (value.empty() || value == "auto" || value == "cpu" || value == "cuda") {
    return absl::OkStatus();
  }
  return Bad(key, value, "auto, cpu or cuda");
}

absl::Status CheckPrecisionName(absl::string_view key, absl::string_view value) {
  if (value.empty() || value == "fp32" || value == "tf32" || value == "bf16" || value == "fp16") {
    return absl::OkStatus();
  }
  return Bad(key, value, "fp32, tf32, bf16 or fp16");
}

constexpr int kMaxDeviceOrdinal = 63;

}  // namespace

absl::StatusOr<DevicePlacement> ParseDevicePlacement(absl::string_view key,
                                                     absl::string_view value) {
  const absl::string_view expected =
      "\"all\" or device ordinals 0..63 separated by ',' (e.g. \"0,1\" or [0, 1])";
  absl::string_view text = absl::StripAsciiWhitespace(value);
  DevicePlacement placement;
  if (text == "all") {
    placement.all = true;
    placement.ordinals.clear();
    return placement;
  }
  if (absl::StrContains(text, "all")) {
    return absl::InvalidArgumentError(
        absl::StrCat(key, ": expected \"all\" or a list of ordinals, not a mix"));
  }
  if (absl::ConsumePrefix(&text, "[") && !absl::ConsumeSuffix(&text, "]")) {
    return Bad(key, value, expected);
  }
  placement.ordinals.clear();
  for (absl::string_view part : absl::StrSplit(text, ',')) {
    int ordinal = -1;
    if (!absl::SimpleAtoi(absl::StripAsciiWhitespace(part), &ordinal) || ordinal < 0 ||
        ordinal > kMaxDeviceOrdinal) {
      return Bad(key, value, expected);
    }
    if (std::find(placement.ordinals.begin(), placement.ordinals.end(), ordinal) !=
        placement.ordinals.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat(key, ": device ", ordinal, " is listed twice in \"", value, "\""));
    }
    placement.ordinals.push_back(ordinal);
  }
  return placement;
}

absl::StatusOr<std::vector<int>> ResolveDevices(const DevicePlacement& placement, int device_count,
                                                absl::string_view backend, absl::string_view key) {
  const std::string sees = device_count == 1
                               ? absl::StrCat("the ", backend, " backend sees 1 device (0)")
                               : absl::StrCat("the ", backend, " backend sees ", device_count,
                                              " devices (0..", device_count - 1, ")");
  if (placement.all) {
    if (device_count < 1) {
      return absl::InvalidArgumentError(absl::StrCat(key, ": all: ", sees));
    }
    std::vector<int> all(static_cast<std::size_t>(device_count));
    for (int d = 0; d < device_count; ++d) all[static_cast<std::size_t>(d)] = d;
    return all;
  }
  for (int ordinal : placement.ordinals) {
    if (ordinal >= device_count) {
      return absl::InvalidArgumentError(
          absl::StrCat(key, ": device ", ordinal, " is not visible: ", sees));
    }
  }
  return placement.ordinals;
}

const std::vector<std::string>& ModelSettingKeys() {
  static const std::vector<std::string> keys = {
      "backend",        "precision",  "sessions", "max-batch", "max-queue-delay-us",
      "wait-when-idle", "queue-size", "devices"};
  return keys;
}

ModelSettings EffectiveSettings(const ModelSettings& defaults, const ModelSpec& spec) {
  ModelSettings s = defaults;
  if (spec.backend) s.backend = *spec.backend;
  if (spec.precision) s.precision = *spec.precision;
  if (spec.sessions) s.sessions = *spec.sessions;
  if (spec.max_batch) s.max_batch = *spec.max_batch;
  if (spec.max_queue_delay_us) s.max_queue_delay_us = *spec.max_queue_delay_us;
  if (spec.wait_when_idle) s.wait_when_idle = *spec.wait_when_idle;
  if (spec.queue_size) s.queue_size = *spec.queue_size;
  if (spec.devices) s.devices = *spec.devices;
  return s;
}

absl::Status CheckModelSettings(const ModelSettings& s, absl::string_view prefix) {
  absl::Status status = CheckBackendName(absl::StrCat(prefix, "backend"), s.backend);
  if (status.ok()) status = CheckPrecisionName(absl::StrCat(prefix, "precision"), s.precision);
  if (status.ok()) status = CheckRange(absl::StrCat(prefix, "sessions"), s.sessions, 1, 64);
  if (status.ok()) status = CheckRange(absl::StrCat(prefix, "max-batch"), s.max_batch, 1, 256);
  if (status.ok()) {
    status =
        CheckRange(absl::StrCat(prefix, "max-queue-delay-us"), s.max_queue_delay_us, 0, 1000000);
  }
  if (status.ok()) {
    status = CheckRange(absl::StrCat(prefix, "queue-size"), s.queue_size, 1, 100000);
  }
  return status;
}

bool IsSafeModelName(absl::string_view name) {
  if (name.empty() || name.size() > 128 || name.front() == '.') return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return absl::ascii_isalnum(c) || c == '_' || c == '-' || c == '.';
  });
}

absl::Status CheckModelSpecs(const std::vector<ModelSpec>& specs) {
  std::set<std::string> seen;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const ModelSpec& spec = specs[i];
    const std::string prefix = absl::StrCat("models[", i, "].");
    if (!IsSafeModelName(spec.name)) {
      return Bad(prefix + "name", spec.name,
                 "a folder name of letters, digits, '_', '-' or '.' (not starting with '.')");
    }
    if (spec.name == "nuss_baseline") {
      return Bad(prefix + "name", spec.name, "a name other than the built-in nuss_baseline");
    }
    if (!seen.insert(spec.name).second) {
      return Bad(prefix + "name", spec.name, "a name not listed before");
    }
    for (const std::string& v : spec.versions) {
      if (!IsSafeModelName(v)) return Bad(prefix + "versions", v, "a version folder name");
    }
    ModelSettings probe;  // overrides checked on their own, defaults checked elsewhere
    probe = EffectiveSettings(probe, spec);
    if (absl::Status s = CheckModelSettings(probe, prefix); !s.ok()) return s;
  }
  return absl::OkStatus();
}

absl::Status SetModelSetting(absl::string_view key, absl::string_view value,
                             absl::string_view full_key, ModelSettings* s) {
  if (key == "backend") {
    if (absl::Status st = CheckBackendName(full_key, value); !st.ok()) return st;
    s->backend = std::string(value);
    return absl::OkStatus();
  }
  if (key == "precision") {
    if (absl::Status st = CheckPrecisionName(full_key, value); !st.ok()) return st;
    s->precision = std::string(value);
    return absl::OkStatus();
  }
  if (key == "wait-when-idle") {
    absl::StatusOr<bool> b = ParseBool(full_key, value);
    if (!b.ok()) return b.status();
    s->wait_when_idle = *b;
    return absl::OkStatus();
  }
  if (key == "devices") {
    absl::StatusOr<DevicePlacement> placement = ParseDevicePlacement(full_key, value);
    if (!placement.ok()) return placement.status();
    s->devices = *std::move(placement);
    return absl::OkStatus();
  }
  int* field = key == "sessions"             ? &s->sessions
               : key == "max-batch"          ? &s->max_batch
               : key == "max-queue-delay-us" ? &s->max_queue_delay_us
               : key == "queue-size"         ? &s->queue_size
                                             : nullptr;
  if (field == nullptr) return absl::NotFoundError(absl::StrCat("unknown model setting ", key));
  absl::StatusOr<int> v = ParseInt(full_key, value);
  if (!v.ok()) return v.status();
  *field = *v;
  return absl::OkStatus();
}

absl::StatusOr<ModelSpec> ParseModelSpec(
    int index, const std::vector<std::pair<std::string, std::string>>& entries) {
  ModelSpec spec;
  const std::string prefix = absl::StrCat("models[", index, "].");
  bool has_name = false;
  for (const auto& [key, value] : entries) {
    const std::string full = prefix + key;
    if (key == "name") {
      spec.name = value;
      has_name = true;
    } else if (key == "versions" || key == "version") {
      if (value == "latest") continue;
      if (value == "all") {
        spec.all_versions = true;
        continue;
      }
      spec.versions.push_back(value);
    } else if (key == "optional") {
      absl::StatusOr<bool> b = ParseBool(full, value);
      if (!b.ok()) return b.status();
      spec.optional = *b;
    } else {
      ModelSettings scratch;
      absl::Status s = SetModelSetting(key, value, full, &scratch);
      if (absl::IsNotFound(s)) {
        return absl::InvalidArgumentError(absl::StrCat("unknown config key \"", full,
                                                       "\"; known keys: name, versions, optional, ",
                                                       absl::StrJoin(ModelSettingKeys(), ", ")));
      }
      if (!s.ok()) return s;
      if (key == "backend") spec.backend = scratch.backend;
      if (key == "precision") spec.precision = scratch.precision;
      if (key == "sessions") spec.sessions = scratch.sessions;
      if (key == "max-batch") spec.max_batch = scratch.max_batch;
      if (key == "max-queue-delay-us") spec.max_queue_delay_us = scratch.max_queue_delay_us;
      if (key == "wait-when-idle") spec.wait_when_idle = scratch.wait_when_idle;
      if (key == "queue-size") spec.queue_size = scratch.queue_size;
      if (key == "devices") spec.devices = scratch.devices;
    }
  }
  if (!has_name) {
    return absl::InvalidArgumentError(absl::StrCat(prefix, "name: required key is missing"));
  }
  if (spec.all_versions && !spec.versions.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(prefix, "versions: expected \"all\", \"latest\" or a list, not a mix"));
  }
  return spec;
}

std::vector<std::string> SplitRepositories(absl::string_view models_dir) {
  return absl::StrSplit(models_dir, ':', absl::SkipEmpty());
}

std::optional<std::string> FindModelFolder(const std::vector<std::string>& repositories,
                                           const std::string& name) {
  for (const std::string& repo : repositories) {
    std::error_code ec;
    const fs::path folder = fs::path(repo) / name;
    if (fs::is_directory(folder, ec)) return folder.string();
  }
  return std::nullopt;
}

std::vector<std::string> ListVersions(const std::string& model_folder) {
  std::vector<std::string> versions;
  std::error_code ec;
  fs::directory_iterator it(model_folder, ec);
  if (ec) return versions;
  for (const fs::directory_entry& entry : it) {
    std::error_code file_ec;
    const std::string v = entry.path().filename().string();
    if (IsSafeModelName(v) && entry.is_directory(file_ec) &&
        fs::is_regular_file(entry.path() / "model.onnx", file_ec)) {
      versions.push_back(v);
    }
  }
  std::sort(versions.begin(), versions.end(),
            [](const std::string& a, const std::string& b) { return VersionNewer(b, a); });
  return versions;
}

std::vector<std::string> ListModelNames(const std::vector<std::string>& repositories) {
  std::set<std::string> names;
  for (const std::string& repo : repositories) {
    std::error_code ec;
    fs::directory_iterator it(repo, ec);
    if (ec) continue;
    for (const fs::directory_entry& entry : it) {
      const std::string name = entry.path().filename().string();
      if (IsSafeModelName(name) && name != "nuss_baseline" &&
          !ListVersions(entry.path().string()).empty()) {
        names.insert(name);
      }
    }
  }
  return {names.begin(), names.end()};
}

std::string FileStamp(const std::string& path) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) return "";
  const auto mtime = fs::last_write_time(path, ec);
  if (ec) return "";
  return absl::StrCat(size, ":", mtime.time_since_epoch().count());
}

}  // namespace dog::server
