// The full per-frame path without any networking: resolve the model, check parameters, decode
// and validate the grid, run the servable, encode the response, fill the stage timing, count the
// outcome in the metrics. Called on worker threads (and directly by the fuzz target).
// Thread-safe; holds references only.
#ifndef DOG_SERVER_INFERENCE_HANDLER_H_
#define DOG_SERVER_INFERENCE_HANDLER_H_

#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "dog/v1/inference.pb.h"
#include "server/metrics.h"
#include "server/model_registry.h"
#include "server/stage_clock.h"

namespace dog::server {

struct FrameOutcome {
  absl::Status status;
  RejectReason reason = RejectReason::kNone;
  // Resolved model name for metrics ("unknown" when none was resolved).
  std::string model = "unknown";
};

class InferenceHandler {
 public:
  InferenceHandler(const ModelRegistry& registry, ServerMetrics& metrics)
      : registry_(registry), metrics_(metrics) {}

  // Computes `task` for `request` into `response`. `received` is when the request arrived,
  // `started` when a worker picked it up (queue time = started - received). Records
  // dog_requests_total, stage durations, domain metrics and rejections under `rpc`.
  FrameOutcome Handle(v1::Task task, absl::string_view rpc, const v1::InferenceRequest& request,
                      SteadyTime received, SteadyTime started,
                      v1::InferenceResponse* response) const;

  // Counts a frame that was answered without reaching Handle() (queue full, deadline passed,
  // cancelled) under `rpc`.
  void CountUnhandled(absl::string_view rpc, const absl::Status& status, RejectReason reason) const;

  // The model label for metrics of a request that never resolved: the task's default model,
  // or "unknown".
  std::string DefaultModelLabel(v1::Task task) const;

 private:
  FrameOutcome Compute(v1::Task task, const v1::InferenceRequest& request, SteadyTime received,
                       SteadyTime started, v1::InferenceResponse* response) const;

  const ModelRegistry& registry_;
  ServerMetrics& metrics_;
};

// Task of an RPC name, for messages: "Segment" -> TASK_SEGMENT.
absl::string_view TaskName(v1::Task task);

}  // namespace dog::server

#endif  // DOG_SERVER_INFERENCE_HANDLER_H_
