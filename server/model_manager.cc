#include "server/model_manager.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <set>
#include <tuple>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "server/baseline_servable.h"
#include "server/stage_clock.h"

namespace dog::server {
namespace {

namespace fs = std::filesystem;

const ModelSpec* FindSpec(const ServerConfig& config, const std::string& name) {
  for (const ModelSpec& spec : config.models) {
    if (spec.name == name) return &spec;
  }
  return nullptr;
}

}  // namespace

ModelManager::ModelManager(ModelRegistry* registry, ServerMetrics* metrics, Executor executor,
                           Logger log)
    : registry_(registry),
      metrics_(metrics),
      executor_(std::move(executor)),
      log_(std::move(log)) {}

void ModelManager::SetOnChange(std::function<void()> on_change) {
  std::lock_guard<std::mutex> lock(mu_);
  on_change_ = std::move(on_change);
}

void ModelManager::Log(const std::string& line) const {
  if (log_) log_(line);
}

void ModelManager::NotifyChange() {
  std::function<void()> f;
  {
    std::lock_guard<std::mutex> lock(mu_);
    f = on_change_;
  }
  if (f) f();
}

void ModelManager::Fail(const Target& target, const std::string& message) {
  Log(absl::StrCat("model \"", target.name, "\" version \"", target.version,
                   "\" is not served: ", message));
  metrics_->CountModelLoad(target.name, false);
  std::lock_guard<std::mutex> lock(mu_);
  Record& record = records_[{target.name, target.version}];
  // A failed reload keeps a served version served (and READY): only record the failure.
  if (record.status.state() == v1::MODEL_STATE_READY) {
    record.status.set_message(
        absl::StrCat("reload failed (still serving the loaded copy): ", message));
    return;
  }
  record.target = target;
  record.status.set_name(target.name);
  record.status.set_version(target.version);
  record.status.set_origin(target.origin);
  record.status.set_state(v1::MODEL_STATE_FAILED);
  record.status.set_message(message);
}

std::vector<ModelManager::Target> ModelManager::DesiredTargets(const ServerConfig& config) {
  const std::vector<std::string> repos = SplitRepositories(config.models_dir);
  std::vector<Target> targets;
  std::set<std::string> listed;
  auto add_versions = [&](const std::string& name, const ModelSpec& spec, bool optional) {
    const std::optional<std::string> folder = FindModelFolder(repos, name);
    const std::vector<std::string> found =
        folder ? ListVersions(*folder) : std::vector<std::string>{};
    const ModelSettings settings = EffectiveSettings(config.model_defaults, spec);
    if (found.empty() && spec.versions.empty()) {
      const std::string why = absl::StrCat("no <version>/model.onnx under \"", name,
                                           "\" in models-dir \"", config.models_dir, "\"");
      if (optional) {
        Log(absl::StrCat("optional model \"", name, "\" skipped: ", why));
      } else {
        Fail(Target{name, "", "", settings, "config"}, why);
      }
      return;
    }
    std::vector<std::string> versions = spec.versions;
    if (versions.empty()) {
      versions = spec.all_versions ? found : std::vector<std::string>{found.back()};
    }
    for (const std::string& v : versions) {
      const std::string path = folder ? (fs::path(*folder) / v / "model.onnx").string() : "";
      if (std::find(found.begin(), found.end(), v) == found.end()) {
        const std::string why = absl::StrCat("version folder \"", v, "\" with model.onnx not found",
                                             folder ? absl::StrCat(" in ", *folder) : "");
        if (optional) {
          Log(absl::StrCat("optional model \"", name, "\" version \"", v, "\" skipped: ", why));
        } else {
          Fail(Target{name, v, path, settings, "config"}, why);
        }
        continue;
      }
      targets.push_back(Target{name, v, path, settings, "config"});
    }
  };
  for (const ModelSpec& spec : config.models) {
    listed.insert(spec.name);
    add_versions(spec.name, spec, spec.optional);
  }
  if (config.model_scan) {
    for (const std::string& name : ListModelNames(repos)) {
      if (listed.count(name) == 0) add_versions(name, ModelSpec{.name = name}, true);
    }
  }
  return targets;
}

absl::StatusOr<v1::ModelStatus> ModelManager::LoadAndPublish(const Target& target) {
  ServerConfig config;
  {
    std::lock_guard<std::mutex> lock(mu_);
    config = config_;
    Record& record = records_[{target.name, target.version}];
    if (record.status.state() != v1::MODEL_STATE_READY) {
      record.status.set_name(target.name);
      record.status.set_version(target.version);
      record.status.set_state(v1::MODEL_STATE_LOADING);
      record.status.set_origin(target.origin);
    }
  }
  CnnLoadRequest request;
  request.name = target.name;
  request.version = target.version;
  request.path = target.path;
  request.settings = target.settings;
  request.server_backend = config.backend;
  request.baseline_defaults = config.baseline;
  request.clustering_defaults = config.clustering;
  request.max_queue_wait_ms = config.max_queue_wait_ms;
  request.executor = executor_;
  request.observer = metrics_->ForModel(target.name);
  const std::string stamp = FileStamp(target.path);
  const SteadyTime start = std::chrono::steady_clock::now();
  absl::StatusOr<std::unique_ptr<CnnServable>> loaded = LoadCnnServable(request, backends_);
  if (!loaded.ok()) {
    Fail(target, std::string(loaded.status().message()));
    return absl::FailedPreconditionError(loaded.status().message());
  }
  const double ms = MicrosBetween(start, std::chrono::steady_clock::now()) / 1000.0;
  std::shared_ptr<const CnnServable> servable = *std::move(loaded);
  {
    std::lock_guard<std::mutex> lock(mu_);
    std::erase_if(created_, [](const std::weak_ptr<const Servable>& w) { return w.expired(); });
    created_.push_back(servable);
  }
  const v1::ModelInfo& info = servable->info();
  absl::StatusOr<std::shared_ptr<const Servable>> old = registry_->Replace(servable);
  if (!old.ok()) {
    Fail(target, std::string(old.status().message()));
    return absl::FailedPreconditionError(old.status().message());
  }
  metrics_->CountModelLoad(target.name, true);
  std::vector<std::string> devices(info.devices().begin(), info.devices().end());
  if (devices.empty()) devices.push_back(info.backend());
  metrics_->ModelLoaded(target.name, target.version, info.backend(), info.precision(), devices,
                        servable->memory_bytes() / static_cast<int64_t>(devices.size()));
  Log(absl::StrCat(*old == nullptr ? "loaded" : "reloaded", " model \"", target.name,
                   "\" version \"", target.version, "\" (", info.architecture(), ", ",
                   info.backend(), " ", info.precision(), ", ", info.rows(), " x ", info.cols(),
                   ", max_batch ", target.settings.max_batch, ", ", target.settings.sessions,
                   " session(s) on ", devices.size() > 1 ? "each of " : "",
                   absl::StrJoin(devices, ", "), ") in ", static_cast<int>(ms), " ms"));
  std::lock_guard<std::mutex> lock(mu_);
  // A "model folder missing" failure of this name is resolved now.
  if (auto it = records_.find({target.name, ""}); it != records_.end() && target.version != "") {
    records_.erase(it);
  }
  Record& record = records_[{target.name, target.version}];
  record.target = target;
  record.file_stamp = stamp;
  v1::ModelStatus& status = record.status;
  status.set_name(target.name);
  status.set_version(target.version);
  status.set_state(v1::MODEL_STATE_READY);
  status.set_message(
      absl::StrCat(*old == nullptr ? "loaded" : "reloaded", " in ", static_cast<int>(ms), " ms"));
  status.set_backend(info.backend());
  status.set_precision(info.precision());
  status.set_memory_bytes(servable->memory_bytes());
  status.set_origin(target.origin);
  return status;
}

std::vector<v1::ModelStatus> ModelManager::ApplyConfig(const ServerConfig& config) {
  std::lock_guard<std::mutex> lifecycle(lifecycle_mu_);
  {
    std::lock_guard<std::mutex> lock(mu_);
    config_ = config;
  }
  registry_->SetDefaultModel(config.default_model);
  const std::vector<Target> desired = DesiredTargets(config);
  std::set<Key> wanted;
  for (const Target& target : desired) {
    wanted.insert({target.name, target.version});
    bool load = true;
    {
      std::lock_guard<std::mutex> lock(mu_);
      auto it = records_.find({target.name, target.version});
      if (it != records_.end() && it->second.status.state() == v1::MODEL_STATE_READY &&
          it->second.target.settings == target.settings && it->second.target.path == target.path &&
          it->second.file_stamp == FileStamp(target.path)) {
        load = false;  // unchanged
        it->second.target.origin = "config";
        it->second.status.set_origin("config");
      }
    }
    if (load) (void)LoadAndPublish(target);
  }
  // Config versions that are no longer listed go (after every new one is in).
  std::vector<Key> stale;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& [key, record] : records_) {
      if (record.target.origin == "config" && wanted.count(key) == 0 &&
          record.status.state() == v1::MODEL_STATE_READY) {
        stale.push_back(key);
      }
    }
  }
  for (const Key& key : stale) (void)UnloadLocked(key.first, key.second);
  NotifyChange();
  return Statuses();
}

absl::StatusOr<ModelManager::Target> ModelManager::AdminTarget(const std::string& name,
                                                               const std::string& version) const {
  if (name == kBaselineModelName) {
    return absl::InvalidArgumentError("name: the built-in nuss_baseline cannot be managed");
  }
  if (!IsSafeModelName(name) || (!version.empty() && !IsSafeModelName(version))) {
    return absl::InvalidArgumentError(absl::StrCat("name/version: expected folder names, got \"",
                                                   name, "\" / \"", version, "\""));
  }
  ServerConfig config;
  {
    std::lock_guard<std::mutex> lock(mu_);
    config = config_;
  }
  const std::optional<std::string> folder =
      FindModelFolder(SplitRepositories(config.models_dir), name);
  const std::vector<std::string> versions =
      folder ? ListVersions(*folder) : std::vector<std::string>{};
  if (versions.empty()) {
    return absl::NotFoundError(absl::StrCat("model \"", name,
                                            "\" has no <version>/model.onnx in "
                                            "models-dir \"",
                                            config.models_dir, "\""));
  }
  const std::string v = version.empty() ? versions.back() : version;
  if (std::find(versions.begin(), versions.end(), v) == versions.end()) {
    return absl::NotFoundError(absl::StrCat("model \"", name, "\" has no version \"", v,
                                            "\"; versions: ", absl::StrJoin(versions, ", ")));
  }
  const ModelSpec* spec = FindSpec(config, name);
  const ModelSettings settings =
      EffectiveSettings(config.model_defaults, spec != nullptr ? *spec : ModelSpec{});
  return Target{name, v, (fs::path(*folder) / v / "model.onnx").string(), settings, "admin"};
}

absl::StatusOr<v1::ModelStatus> ModelManager::Load(const std::string& name,
                                                   const std::string& version) {
  absl::StatusOr<v1::ModelStatus> result;
  {
    std::lock_guard<std::mutex> lifecycle(lifecycle_mu_);
    absl::StatusOr<Target> target = AdminTarget(name, version);
    if (!target.ok()) return target.status();
    {
      std::lock_guard<std::mutex> lock(mu_);
      auto it = records_.find({target->name, target->version});
      if (it != records_.end() && it->second.status.state() == v1::MODEL_STATE_READY) {
        return it->second.status;  // already served
      }
    }
    result = LoadAndPublish(*target);
  }
  NotifyChange();
  return result;
}

absl::StatusOr<std::vector<v1::ModelStatus>> ModelManager::Reload(const std::string& name,
                                                                  const std::string& version) {
  std::vector<v1::ModelStatus> out;
  {
    std::lock_guard<std::mutex> lifecycle(lifecycle_mu_);
    std::vector<Target> targets;
    {
      std::lock_guard<std::mutex> lock(mu_);
      for (const auto& [key, record] : records_) {
        if (key.first == name && (version.empty() || key.second == version) &&
            record.status.state() == v1::MODEL_STATE_READY) {
          targets.push_back(record.target);
        }
      }
    }
    if (targets.empty()) {
      return absl::NotFoundError(absl::StrCat("model \"", name, "\"",
                                              version.empty() ? "" : " version \"" + version + "\"",
                                              " is not loaded"));
    }
    for (const Target& target : targets) {
      absl::StatusOr<v1::ModelStatus> s = LoadAndPublish(target);
      if (!s.ok()) return s.status();
      out.push_back(*s);
    }
  }
  NotifyChange();
  return out;
}

absl::StatusOr<std::vector<v1::ModelStatus>> ModelManager::Unload(const std::string& name,
                                                                  const std::string& version) {
  absl::StatusOr<std::vector<v1::ModelStatus>> out;
  {
    std::lock_guard<std::mutex> lifecycle(lifecycle_mu_);
    out = UnloadLocked(name, version);
  }
  NotifyChange();
  return out;
}

absl::StatusOr<std::vector<v1::ModelStatus>> ModelManager::UnloadLocked(
    const std::string& name, const std::string& version) {
  if (name == kBaselineModelName) {
    return absl::InvalidArgumentError("name: the built-in nuss_baseline cannot be unloaded");
  }
  std::vector<std::shared_ptr<const Servable>> removed;
  for (const auto& s : registry_->All()) {
    if (s->info().name() == name && (version.empty() || s->info().version() == version)) {
      if (registry_->Unregister(name, s->info().version()).ok()) removed.push_back(s);
    }
  }
  if (removed.empty()) {
    return absl::NotFoundError(absl::StrCat("model \"", name, "\"",
                                            version.empty() ? "" : " version \"" + version + "\"",
                                            " is not loaded"));
  }
  std::vector<v1::ModelStatus> out;
  for (const auto& s : removed) {
    metrics_->ModelUnloaded(s->info().name(), s->info().version());
    Log(absl::StrCat("unloaded model \"", s->info().name(), "\" version \"", s->info().version(),
                     "\""));
    std::lock_guard<std::mutex> lock(mu_);
    v1::ModelStatus& status = records_[{s->info().name(), s->info().version()}].status;
    status.set_state(v1::MODEL_STATE_UNLOADED);
    status.set_message("unloaded");
    out.push_back(status);
  }
  return out;
}

void ModelManager::DrainAll() {
  std::vector<std::shared_ptr<const Servable>> alive;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& w : created_) {
      if (auto s = w.lock()) alive.push_back(std::move(s));
    }
  }
  for (const auto& s : alive) s->Drain();
}

std::vector<v1::ModelStatus> ModelManager::Statuses() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<v1::ModelStatus> out;
  for (const auto& [key, record] : records_) out.push_back(record.status);
  return out;
}

std::vector<std::string> ModelManager::KnownNames() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::set<std::string> names;
  for (const auto& [key, record] : records_) names.insert(key.first);
  return {names.begin(), names.end()};
}

std::vector<std::string> ModelManager::FailedNames() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::set<std::string> served, failed;
  for (const auto& [key, record] : records_) {
    if (record.status.state() == v1::MODEL_STATE_READY) served.insert(key.first);
    if (record.status.state() == v1::MODEL_STATE_FAILED) failed.insert(key.first);
  }
  std::vector<std::string> out;
  for (const std::string& name : failed) {
    if (served.count(name) == 0) out.push_back(name);
  }
  return out;
}

}  // namespace dog::server
