// Loading one CNN model version for serving: ONNX import (core/engine), backend choice (`auto`:
// cuda when it is compiled in and a device is visible, else cpu), device placement (`devices`:
// the model is loaded once per device, weights on that device), engine load with the configured
// precision and max_batch, `sessions` sessions per device, and the warm-up — every session runs
// every batch size 1..max_batch once (on CUDA this also captures the graphs) before the servable
// is returned, so it is ready when registered. A device that fails to load or warm up fails the
// version (a reload then keeps the previous version serving). Thread-safe.
#ifndef DOG_SERVER_CNN_LOADER_H_
#define DOG_SERVER_CNN_LOADER_H_

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/baseline/nuss_baseline.h"
#include "core/engine/backend.h"
#include "core/engine/onnx_import.h"
#include "core/objects/objects.h"
#include "server/cnn_servable.h"
#include "server/model_config.h"

namespace dog::server {

// The backends of one server, created on first use and shared by all models. Thread-safe.
class BackendSet {
 public:
  // Creates a backend by name ("cpu", "cuda"); errors as engine::CreateBackend.
  using Factory =
      std::function<absl::StatusOr<std::unique_ptr<engine::Backend>>(const std::string& name)>;
  using CompiledList = std::function<std::vector<std::string>()>;

  // The engine's registry (core/engine/registry.h).
  BackendSet();
  // Another source of backends (tests: a backend that sees several devices); `compiled` lists the
  // names `factory` knows, in order of preference for "auto".
  BackendSet(Factory factory, CompiledList compiled);

  // "auto", "cpu" or "cuda". NOT_FOUND / UNAVAILABLE from core/engine/registry.h (e.g. "cuda"
  // without a GPU); "auto" never fails when cpu is compiled in.
  absl::StatusOr<const engine::Backend*> Get(const std::string& name);

  // engine::Backend::PinHostMemory with the first backend created so far that pins anything
  // (cuda); nullptr when none does.
  absl::StatusOr<std::unique_ptr<engine::HostMemoryPin>> PinHostMemory(std::span<std::byte> bytes);

 private:
  const Factory factory_;
  const CompiledList compiled_;
  std::mutex mu_;
  std::map<std::string, std::unique_ptr<engine::Backend>> backends_;
};

// The label of device `ordinal` of backend `backend`: "cpu" (one device), else "cuda:1" etc.
std::string DeviceLabel(const std::string& backend, int ordinal);

struct CnnLoadRequest {
  std::string name;
  std::string version;
  std::string path;                     // .../<name>/<version>/model.onnx
  ModelSettings settings;               // effective (EffectiveSettings)
  std::string server_backend = "auto";  // used when settings.backend is ""
  BaselineParams baseline_defaults;
  ClusterParams clustering_defaults;
  int max_queue_wait_ms = 0;  // the server's max-queue-wait-ms (model queue wait bound)
  Executor executor;
  std::shared_ptr<BatchObserver> observer;
};

// The servable, warmed up and ready. Errors name the model, version and file: INVALID_ARGUMENT
// for a bad file or metadata, NOT_FOUND / UNAVAILABLE for a missing backend or device, the
// engine's error for a failed load or warm-up.
absl::StatusOr<std::unique_ptr<CnnServable>> LoadCnnServable(const CnnLoadRequest& request,
                                                             BackendSet& backends);

// dog.v1.ModelInfo of an imported model served with `engine_info` and `settings`.
v1::ModelInfo CnnModelInfo(const std::string& name, const std::string& version,
                           const engine::ImportedModel& model, const engine::ModelInfo& engine_info,
                           const ModelSettings& settings);

// Estimated bytes on one device: weights at the model's precision plus, per session, every
// activation of the graph at max_batch (an upper bound: backends reuse buffers).
int64_t EstimateModelBytes(const engine::ImportedModel& model, engine::Precision precision,
                           int max_batch, int sessions);

}  // namespace dog::server

#endif  // DOG_SERVER_CNN_LOADER_H_
