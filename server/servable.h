// The seam between the gRPC adapter and whatever computes a frame: the Nuss baseline today, CNN
// models (core/engine sessions) later. A Servable is one loaded (name, version); the registry
// (model_registry.h) owns them and resolves requests to them. Implementations are immutable
// after construction and Run() is called concurrently from the worker threads.
#ifndef DOG_SERVER_SERVABLE_H_
#define DOG_SERVER_SERVABLE_H_

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/grid/grid.h"
#include "core/objects/objects.h"
#include "dog/v1/inference.pb.h"

namespace dog::server {

// What a servable computed for one frame, in core types; the handler encodes it.
struct FrameResult {
  std::vector<uint8_t> labels;             // one CellLabel per cell
  std::vector<float> dynamic_probability;  // P(dynamic) per cell; empty when not produced
  std::vector<float> orientation;          // per-cell heading (rad); empty when not produced
  std::vector<DynamicObject> objects;
  float occupancy_threshold = 0.0f;  // the thresholds actually applied
  float mahalanobis_threshold = 0.0f;
  float decision_threshold = 0.0f;
};

// Microseconds spent in the servable's own stages (StageTiming fields of the same names).
struct ServableTiming {
  double preprocess_us = 0.0;
  double infer_us = 0.0;
  double postprocess_us = 0.0;
};

class Servable {
 public:
  virtual ~Servable() = default;

  // Name, version, tasks served, parameters and readiness; constant for the servable's life.
  virtual const v1::ModelInfo& info() const = 0;

  // Cheap checks of the request's parameters, run before the grid is decoded.
  // INVALID_ARGUMENT naming the wire field (e.g. "baseline.occupancy_threshold").
  virtual absl::Status CheckRequest(v1::Task task, const v1::InferenceRequest& request) const = 0;

  // Computes one validated frame for `task` (one of info().tasks()). Thread-safe.
  virtual absl::StatusOr<FrameResult> Run(v1::Task task, const v1::InferenceRequest& request,
                                          const Grid& grid, ServableTiming* timing) const = 0;
};

// True when `servable` lists `task` in its ModelInfo.
bool Serves(const Servable& servable, v1::Task task);

}  // namespace dog::server

#endif  // DOG_SERVER_SERVABLE_H_
