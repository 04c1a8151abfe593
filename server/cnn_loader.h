// Loading one CNN model version for serving: ONNX import (core/engine), backend choice (`auto`:
// cuda when it is compiled in and a device is visible, else cpu), engine load with the
// configured precision and max_batch, one session per configured session, and the warm-up —
// every session runs every batch size 1..max_batch once (on CUDA this also captures the graphs)
// before the servable is returned, so it is ready when registered. Thread-safe.
#ifndef DOG_SERVER_CNN_LOADER_H_
#define DOG_SERVER_CNN_LOADER_H_

#include <map>
#include <memory>
#include <mutex>
#include <string>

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
  // "auto", "cpu" or "cuda". NOT_FOUND / UNAVAILABLE from core/engine/registry.h (e.g. "cuda"
  // without a GPU); "auto" never fails when cpu is compiled in.
  absl::StatusOr<const engine::Backend*> Get(const std::string& name);

 private:
  std::mutex mu_;
  std::map<std::string, std::unique_ptr<engine::Backend>> backends_;
};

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

// Estimated bytes: weights at the model's precision plus, per session, every activation of the
// graph at max_batch (an upper bound: backends reuse buffers).
int64_t EstimateModelBytes(const engine::ImportedModel& model, engine::Precision precision,
                           int max_batch, int sessions);

}  // namespace dog::server

#endif  // DOG_SERVER_CNN_LOADER_H_
