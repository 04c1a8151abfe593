// The full per-frame path without any networking: resolve the model, check parameters, decode
// and validate the grid, hand the frame to the servable (computed inline for the baseline,
// queued in the model's batcher for CNN models), encode the response, fill the stage timing,
// count the outcome in the metrics. Start() runs on worker threads; its callback may run on
// another thread (the server's executor) when the servable batches. Handle() is the synchronous
// form (fuzz target, tests). Thread-safe; holds references only.
#ifndef DOG_SERVER_INFERENCE_HANDLER_H_
#define DOG_SERVER_INFERENCE_HANDLER_H_

#include <chrono>
#include <functional>
#include <string>

#include "absl/functional/any_invocable.h"
#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "dog/v1/inference.pb.h"
#include "server/metrics.h"
#include "server/model_registry.h"
#include "server/shared_memory_frame.h"
#include "server/shared_memory_registry.h"
#include "server/stage_clock.h"

namespace dog::server {

struct FrameOutcome {
  absl::Status status;
  RejectReason reason = RejectReason::kNone;
  // Resolved model name for metrics ("unknown" when none was resolved).
  std::string model = "unknown";
};

// What queued work needs to know about its call.
struct CallInfo {
  std::chrono::system_clock::time_point deadline = std::chrono::system_clock::time_point::max();
  std::function<bool()> is_cancelled;   // thread-safe; null = never
  std::function<bool()> is_superseded;  // thread-safe; null = never (stream latest_wins)
};

using OutcomeCallback = absl::AnyInvocable<void(FrameOutcome) &&>;

class InferenceHandler {
 public:
  // `shared_memory`: the regions requests may name (docs/shared-memory.md); null: shared memory
  // is off and requests that name a region are refused FAILED_PRECONDITION.
  InferenceHandler(const ModelRegistry& registry, ServerMetrics& metrics,
                   const SharedMemoryRegistry* shared_memory = nullptr)
      : registry_(registry), metrics_(metrics), shared_memory_(shared_memory) {}

  // Computes `task` for `request` into `response` and calls `done` exactly once (inline, or
  // later on the servable's executor). `request` and `response` must stay valid until then.
  // `received` is when the request arrived, `started` when a worker picked it up. Records
  // dog_requests_total, stage durations, domain metrics and rejections under `rpc`.
  void Start(v1::Task task, absl::string_view rpc, const v1::InferenceRequest& request,
             SteadyTime received, SteadyTime started, CallInfo call,
             v1::InferenceResponse* response, OutcomeCallback done) const;

  // Synchronous Start() (no deadline, never cancelled). Must not be called on the thread pool
  // that runs the servables' post-processing.
  FrameOutcome Handle(v1::Task task, absl::string_view rpc, const v1::InferenceRequest& request,
                      SteadyTime received, SteadyTime started,
                      v1::InferenceResponse* response) const;

  // Counts a frame that was answered without reaching Start() (queue full, deadline passed,
  // cancelled, superseded) under `rpc`, with `model` from ModelLabel().
  void CountUnhandled(absl::string_view rpc, const absl::Status& status, RejectReason reason,
                      absl::string_view model = "unknown") const;

  // The model label for metrics of `request` before it is computed: the model it resolves to,
  // or "unknown" (never the client's text, so label values stay bounded).
  std::string ModelLabel(v1::Task task, const v1::InferenceRequest& request) const;

  // The model label for metrics of a request that never resolved: the task's default model,
  // or "unknown".
  std::string DefaultModelLabel(v1::Task task) const;

 private:
  void Finish(v1::Task task, absl::string_view rpc, const v1::InferenceRequest& request,
              SteadyTime received, SteadyTime started, double decode_us,
              std::shared_ptr<const Servable> servable, absl::StatusOr<FrameResult> result,
              const ServableTiming& stages, const SharedMemoryOutput& output,
              v1::InferenceResponse* response, OutcomeCallback done) const;
  void Answer(FrameOutcome outcome, absl::string_view rpc, v1::InferenceResponse* response,
              OutcomeCallback done) const;

  const ModelRegistry& registry_;
  ServerMetrics& metrics_;
  const SharedMemoryRegistry* shared_memory_;
};

// Task of an RPC name, for messages: "Segment" -> TASK_SEGMENT.
absl::string_view TaskName(v1::Task task);

}  // namespace dog::server

#endif  // DOG_SERVER_INFERENCE_HANDLER_H_
