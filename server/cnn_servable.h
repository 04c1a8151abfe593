// A CNN model (core/engine) as a Servable: tasks TASK_SEGMENT and, when the model has
// orientation heads, TASK_ORIENT. Frames are queued in the model's dynamic batcher (batcher.h)
// and run by the engine's frame path (Session::RunFrames: encode, network, softmax, occupancy
// refinement, labels, per-cell orientation angle); the rest runs on the server's executor:
//
//   - objects: DBSCAN (core/objects) over the refined dynamic cells, hull, centroid, mean
//     velocity, heading from the mean velocity (thesis eq. 3.9);
//   - score: mean dynamic probability over the object's cells;
//   - Orient: heading_cnn_rad = MeanHeading over the cluster of (sin a, cos a), where a is the
//     engine's per-cell angle atan2(s, c) of the heads' outputs (s, c). This is the mean of the
//     heads' unit vectors (s, c) / |(s, c)|; it equals the thesis' mean of the raw sin and cos
//     outputs (§3.2.1) only when |(s, c)| is the same in every cell (e.g. 1, as the training
//     loss pushes for). Cells where the heads are uncertain (small |(s, c)|) weigh as much as
//     confident ones here. (The engine's FrameResult does not expose the raw planes.)
//   - compare_with_baseline: baseline_comparison.h.
//
// Devices: the model may be loaded on several devices (DeviceSessions); their sessions feed from
// the one batcher queue, which balances frames across devices by load (batcher.h).
//
// Thread-safety: every method is const and thread-safe; the batcher owns the sessions.
#ifndef DOG_SERVER_CNN_SERVABLE_H_
#define DOG_SERVER_CNN_SERVABLE_H_

#include <functional>
#include <memory>

#include "absl/functional/any_invocable.h"
#include "absl/status/statusor.h"
#include "core/baseline/nuss_baseline.h"
#include "core/engine/backend.h"
#include "core/objects/objects.h"
#include "server/batcher.h"
#include "server/servable.h"

namespace dog::server {

// Runs a task on another thread (the server's worker pool); must always run it.
using Executor = std::function<void(absl::AnyInvocable<void() &&>)>;

struct CnnServableParts {
  v1::ModelInfo info;  // complete (name, version, tasks, description, backend, ...), ready
  // One per device, each with its model (same network and options on each) and warmed-up
  // sessions.
  std::vector<DeviceSessions> devices;
  Batcher::Options batching;
  BaselineParams baseline_defaults;  // occupancy threshold default; compare_with_baseline
  ClusterParams clustering_defaults;
  int64_t memory_bytes = 0;
  Executor executor;                        // required
  std::shared_ptr<BatchObserver> observer;  // may be null
};

class CnnServable final : public Servable {
 public:
  // INVALID_ARGUMENT when a part is missing.
  static absl::StatusOr<std::unique_ptr<CnnServable>> Create(CnnServableParts parts);
  ~CnnServable() override;  // drains the batcher (queued frames are answered)

  const v1::ModelInfo& info() const override { return info_; }
  absl::Status CheckRequest(v1::Task task, const v1::InferenceRequest& request) const override;
  // Synchronous: queues the frame and waits; post-processing runs on the session thread.
  absl::StatusOr<FrameResult> Run(v1::Task task, const v1::InferenceRequest& request,
                                  const Grid& grid, ServableTiming* timing) const override;
  void Submit(FrameWork work, FrameDone done) const override;
  ExpectedFrame ExpectFrame() const override { return batcher_->Expect(); }
  int64_t memory_bytes() const override { return memory_bytes_; }
  bool keeps_wire_planes() const override { return model_->info().uploads_wire_planes; }
  void Drain() const override { batcher_->Shutdown(); }

  const engine::ModelInfo& engine_info() const { return model_->info(); }
  std::size_t queue_depth() const { return batcher_->depth(); }
  std::vector<DeviceLoad> device_loads() const { return batcher_->device_loads(); }

 private:
  explicit CnnServable(CnnServableParts parts);
  // Queues `work`; `post_inline`: post-process on the session thread instead of the executor.
  void Enqueue(FrameWork work, FrameDone done, bool post_inline) const;
  absl::StatusOr<FrameResult> Postprocess(const FrameWork& work, engine::FrameResult frame,
                                          ServableTiming* timing) const;
  engine::FrameOptions OptionsFor(v1::Task task, const v1::InferenceRequest& request) const;

  v1::ModelInfo info_;
  std::shared_ptr<const engine::Model> model_;  // the first device's (engine_info)
  BaselineParams baseline_defaults_;
  ClusterParams clustering_defaults_;
  int64_t memory_bytes_ = 0;
  Executor executor_;
  std::shared_ptr<BatchObserver> observer_;
  std::unique_ptr<Batcher> batcher_;  // last: its threads stop before the rest goes
};

// Mean dynamic probability over `cells` (0 for none): the CNN object score. The score is taken
// from the plane the answer carries: the float32 values for a FLOAT32 or FLOAT16 answer, the UINT8
// plane (q / 255) for a UINT8 one or none, so that it is the mean of what the client decodes.
float CnnObjectScore(const DynamicObject& object, std::span<const float> probability);
float CnnObjectScore(const DynamicObject& object, std::span<const uint8_t> probability_uint8);

// The Orient heading of `object` from the per-cell angle plane (see the header comment).
std::optional<double> CnnObjectHeading(const DynamicObject& object,
                                       std::span<const float> orientation);

}  // namespace dog::server

#endif  // DOG_SERVER_CNN_SERVABLE_H_
