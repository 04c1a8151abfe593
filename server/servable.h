// The seam between the gRPC adapter and whatever computes a frame: the Nuss baseline
// (baseline_servable.h) and CNN models (cnn_servable.h, core/engine sessions behind a dynamic
// batcher). A Servable is one loaded (name, version); the registry (model_registry.h) shares
// them with the requests that resolved them, so an unloaded servable lives until its last
// request is answered. Implementations are immutable after construction; Run() and Submit() are
// called concurrently from the worker threads.
#ifndef DOG_SERVER_SERVABLE_H_
#define DOG_SERVER_SERVABLE_H_

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "absl/functional/any_invocable.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/grid/grid.h"
#include "core/objects/objects.h"
#include "dog/v1/inference.pb.h"
#include "server/baseline_comparison.h"
#include "server/expected_frame.h"

namespace dog::server {

// What a servable computed for one frame, in core types; the handler encodes it.
struct FrameResult {
  std::vector<CellLabel> labels;           // one per cell (LabelBytes: as bytes)
  std::vector<float> dynamic_probability;  // P(dynamic) per cell; empty when not produced
  // The same as the answer's UINT8 plane (kUnitIntervalUint8), when the servable produced
  // it that way; a UINT8 answer is taken from here when it is not empty.
  std::vector<uint8_t> dynamic_probability_uint8;
  std::vector<float> orientation;  // per-cell heading (rad); empty when not produced
  std::vector<DynamicObject> objects;
  float occupancy_threshold = 0.0f;  // the thresholds actually applied
  float mahalanobis_threshold = 0.0f;
  float decision_threshold = 0.0f;
  std::optional<BaselineAgreement> comparison;  // compare_with_baseline
};

// Microseconds spent in the servable's own stages (StageTiming fields of the same names).
struct ServableTiming {
  double queue_us = 0.0;  // waiting in the servable's own queue (the model's batcher)
  double preprocess_us = 0.0;
  double infer_us = 0.0;
  double postprocess_us = 0.0;
  int batch_size = 0;  // frames in the engine call (0: not batched)
};

// One decoded frame handed to Submit(). `request` stays valid until `done` has been called.
struct FrameWork {
  v1::Task task = v1::TASK_UNSPECIFIED;
  const v1::InferenceRequest* request = nullptr;
  std::shared_ptr<const Grid> grid;  // validated
  std::chrono::system_clock::time_point deadline = std::chrono::system_clock::time_point::max();
  std::function<bool()> is_cancelled;   // thread-safe; null = never
  std::function<bool()> is_superseded;  // thread-safe; null = never (stream latest_wins)
  ExpectedFrame expected;               // this frame's ExpectFrame(), released once it is queued
};
// Called exactly once with the result (or why there is none) and the servable's stage times.
using FrameDone = absl::AnyInvocable<void(absl::StatusOr<FrameResult>, ServableTiming) &&>;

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

  // Announces a frame for this servable that is being decoded and will be submitted (with the
  // result in FrameWork::expected) or abandoned (the result destroyed). Batching servables use it
  // to tell an idle model from one whose next frame is on its way; the default announces nothing.
  virtual ExpectedFrame ExpectFrame() const { return {}; }

  // Asynchronous form. The default runs Run() on the calling thread and calls `done` before
  // returning; batching servables queue the frame and call `done` later on another thread
  // (UNAVAILABLE when their queue is full, DEADLINE_EXCEEDED / CANCELLED when the frame expired
  // or was cancelled before device work).
  virtual void Submit(FrameWork work, FrameDone done) const {
    ServableTiming timing;
    absl::StatusOr<FrameResult> result = Run(work.task, *work.request, *work.grid, &timing);
    std::move(done)(std::move(result), timing);
  }

  // Whether grids for this servable should keep their wire planes (wire::KeepWirePlanes): its
  // backend uploads those bytes instead of the float32 planes (ModelInfo::uploads_wire_planes).
  virtual bool keeps_wire_planes() const { return false; }

  // Estimated bytes held for this servable (weights and per-session buffers); 0 when negligible.
  virtual int64_t memory_bytes() const { return 0; }

  // Shutdown: stops accepting frames and answers every queued one (computed, or dropped when
  // cancelled or expired) before returning. Idempotent; later Submit() calls are answered
  // UNAVAILABLE. Servables without a queue have nothing to do.
  virtual void Drain() const {}
};

// True when `servable` lists `task` in its ModelInfo.
bool Serves(const Servable& servable, v1::Task task);

}  // namespace dog::server

#endif  // DOG_SERVER_SERVABLE_H_
