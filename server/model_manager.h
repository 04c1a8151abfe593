// The lifecycle of CNN model versions (docs/serving.md, "Lifecycle"): which versions the config
// asks for, loading them (cnn_loader.h: import, device placement, warm-up) off the serving path,
// and publishing them in the registry — always load-before-unload, so a request never finds a
// task without a model during a swap:
//
//   - Load: a version that is not served is loaded, warmed up, then registered.
//   - Reload: a fresh copy of a served version is loaded and warmed up, then replaces the old
//     one in the registry in one step; the old copy answers what it already accepted and goes
//     when its last request is answered.
//   - Unload: the version leaves the registry; accepted requests are still answered.
//   - ApplyConfig (start-up, SIGHUP, DogAdmin.ReloadConfig): loads what the config lists and is
//     not served, reloads served config versions whose settings or model file changed, unloads
//     config versions no longer listed. Versions loaded through DogAdmin.LoadModel are left
//     alone by ApplyConfig.
//
// A version that fails to load is reported (log line, ModelStatus FAILED with the reason,
// dog_model_loads_total{result="failed"}, health NOT_SERVING for a name without any served
// version) and never served; the others keep serving. A missing folder of an `optional` model
// is a log line only.
//
// Thread-safety: all methods are thread-safe; lifecycle operations run one at a time (a second
// waits), requests are served throughout.
#ifndef DOG_SERVER_MODEL_MANAGER_H_
#define DOG_SERVER_MODEL_MANAGER_H_

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "dog/v1/admin.pb.h"
#include "server/cnn_loader.h"
#include "server/config.h"
#include "server/metrics.h"
#include "server/model_registry.h"

namespace dog::server {

class ModelManager {
 public:
  using Logger = std::function<void(const std::string& line)>;

  // `registry` and `metrics` outlive the manager; `executor` runs CNN post-processing.
  ModelManager(ModelRegistry* registry, ServerMetrics* metrics, Executor executor, Logger log);

  // Called after every lifecycle operation (health updates). Set once the server runs.
  void SetOnChange(std::function<void()> on_change);

  // Reconciles the served config models with `config` (see the header comment). Never fails as a
  // whole: per-version failures are reported. Returns the statuses of every known version.
  std::vector<v1::ModelStatus> ApplyConfig(const ServerConfig& config);

  // DogAdmin operations. NOT_FOUND for an unknown folder / version, INVALID_ARGUMENT for a bad
  // name or the built-in baseline, the load error (FAILED_PRECONDITION wrapping it) when the
  // load fails.
  absl::StatusOr<v1::ModelStatus> Load(const std::string& name, const std::string& version);
  absl::StatusOr<std::vector<v1::ModelStatus>> Reload(const std::string& name,
                                                      const std::string& version);
  absl::StatusOr<std::vector<v1::ModelStatus>> Unload(const std::string& name,
                                                      const std::string& version);

  std::vector<v1::ModelStatus> Statuses() const;

  // Drain() of every CNN servable this manager created that is still alive (served, or held by
  // requests after an unload or reload). Server shutdown, before the executor stops.
  void DrainAll();
  // Names of models with a FAILED version and no served one (health NOT_SERVING).
  std::vector<std::string> FailedNames() const;
  // Every model name the manager has seen (served or not), for health.
  std::vector<std::string> KnownNames() const;

  // Host memory page-locked for the devices of the backends the models use (BackendSet).
  // Thread-safe.
  absl::StatusOr<std::unique_ptr<engine::HostMemoryPin>> PinHostMemory(std::span<std::byte> bytes) {
    return backends_.PinHostMemory(bytes);
  }

 private:
  struct Target {  // one version a config (or an admin call) asks for
    std::string name, version, path;
    ModelSettings settings;
    std::string origin;  // "config" or "admin"
  };
  struct Record {
    v1::ModelStatus status;
    Target target;
    std::string file_stamp;  // size and mtime of model.onnx when loaded
  };
  using Key = std::pair<std::string, std::string>;

  // Reads what `config` asks for; logs skipped optional models; missing required ones become
  // FAILED records. Called with lifecycle_mu_ held.
  std::vector<Target> DesiredTargets(const ServerConfig& config);
  // Loads `target` and publishes it (Replace). Called with lifecycle_mu_ held.
  absl::StatusOr<v1::ModelStatus> LoadAndPublish(const Target& target);
  absl::StatusOr<std::vector<v1::ModelStatus>> UnloadLocked(const std::string& name,
                                                            const std::string& version);
  absl::StatusOr<Target> AdminTarget(const std::string& name, const std::string& version) const;
  void Fail(const Target& target, const std::string& message);
  void Log(const std::string& line) const;
  void NotifyChange();

  ModelRegistry* const registry_;
  ServerMetrics* const metrics_;
  const Executor executor_;
  const Logger log_;
  BackendSet backends_;

  std::mutex lifecycle_mu_;  // one lifecycle operation at a time
  mutable std::mutex mu_;    // guards the fields below
  ServerConfig config_;      // the last applied config (settings of admin loads)
  std::map<Key, Record> records_;
  std::vector<std::weak_ptr<const Servable>> created_;
  std::function<void()> on_change_;
};

}  // namespace dog::server

#endif  // DOG_SERVER_MODEL_MANAGER_H_
