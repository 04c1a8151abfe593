#include "server/inference_service.h"

#include <chrono>
#include <string>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "server/status_map.h"
#include "server/stream_reactor.h"

namespace dog::server {

bool IsSameHostPeer(absl::string_view peer) {
  return absl::StartsWith(peer, "unix:") || absl::StartsWith(peer, "ipv4:127.") ||
         absl::StartsWith(peer, "ipv6:[::1]:") || absl::StartsWith(peer, "ipv6:%5B::1%5D:");
}

absl::Status WorkerQueueRefusal(const WorkerPool& pool, const WorkerPool::Refusal& refusal) {
  if (refusal.backlogged) {
    return absl::UnavailableError(
        absl::StrFormat("server busy: the oldest request in the worker queue has waited %.1f ms "
                        "(max-queue-wait-ms %d); retry after %s ms with backoff",
                        refusal.oldest_wait_ms, static_cast<int>(pool.max_wait().count() / 1000),
                        kRetryPushbackMs));
  }
  return absl::UnavailableError(absl::StrCat("server busy: the worker queue is full (",
                                             pool.capacity(), " frames waiting); retry after ",
                                             kRetryPushbackMs, " ms with backoff"));
}

absl::Status WorkerWaitRefusal(const WorkerPool& pool, double waited_us) {
  return absl::UnavailableError(absl::StrFormat(
      "server busy: the request waited %.1f ms for a worker (max-queue-wait-ms %d); no work was "
      "done; retry after %s ms with backoff",
      waited_us / 1000.0, static_cast<int>(pool.max_wait().count() / 1000), kRetryPushbackMs));
}

grpc::ServerUnaryReactor* InferenceService::Segment(grpc::CallbackServerContext* context,
                                                    const v1::InferenceRequest* request,
                                                    v1::InferenceResponse* response) {
  return Unary(v1::TASK_SEGMENT, "Segment", context, request, response);
}

grpc::ServerUnaryReactor* InferenceService::Orient(grpc::CallbackServerContext* context,
                                                   const v1::InferenceRequest* request,
                                                   v1::InferenceResponse* response) {
  return Unary(v1::TASK_ORIENT, "Orient", context, request, response);
}

grpc::ServerUnaryReactor* InferenceService::Baseline(grpc::CallbackServerContext* context,
                                                     const v1::InferenceRequest* request,
                                                     v1::InferenceResponse* response) {
  return Unary(v1::TASK_BASELINE, "Baseline", context, request, response);
}

absl::Status InferenceService::Authorize(grpc::CallbackServerContext* context,
                                         absl::string_view rpc) {
  absl::Status s =
      deps_.auth == nullptr ? absl::OkStatus() : deps_.auth->Check(*context, AuthScope::kInference);
  if (!s.ok()) deps_.handler->CountUnhandled(rpc, s, RejectReason::kUnauthenticated);
  return s;
}

grpc::ServerUnaryReactor* InferenceService::Unary(v1::Task task, absl::string_view rpc,
                                                  grpc::CallbackServerContext* context,
                                                  const v1::InferenceRequest* request,
                                                  v1::InferenceResponse* response) {
  const SteadyTime received = std::chrono::steady_clock::now();
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  if (absl::Status s = Authorize(context, rpc); !s.ok()) {
    reactor->Finish(ToGrpcStatus(s));
    return reactor;
  }
  deps_.metrics->inflight().Increment();
  // The context, request, response and reactor stay valid until Finish() is called.
  WorkerPool::Refusal refusal;
  const bool queued = deps_.pool->TrySubmit(
      [this, task, rpc, context, request, response, reactor, received] {
        const SteadyTime started = std::chrono::steady_clock::now();
        absl::Status status;
        // A passed deadline also cancels the call, so it is tested first (the better reason).
        if (context->deadline() <= std::chrono::system_clock::now()) {
          status = absl::DeadlineExceededError(absl::StrFormat(
              "the deadline passed while the request waited %.1f ms in the queue; no work was done",
              MicrosBetween(received, started) / 1000.0));
          const std::string model = deps_.handler->ModelLabel(task, *request);
          deps_.handler->CountUnhandled(rpc, status, RejectReason::kDeadlineExceeded, model);
          deps_.metrics->CountExpired(model, "worker");
        } else if (context->IsCancelled()) {
          status = absl::CancelledError("the call was cancelled before compute started");
          deps_.handler->CountUnhandled(rpc, status, RejectReason::kCancelled,
                                        deps_.handler->ModelLabel(task, *request));
        } else if (const double waited = MicrosBetween(received, started);
                   deps_.max_queue_wait.count() > 0 && waited > deps_.max_queue_wait.count()) {
          // Admission keeps the backlog short; this bounds the wait of every admitted call.
          status = WorkerWaitRefusal(*deps_.pool, waited);
          deps_.handler->CountUnhandled(rpc, status, RejectReason::kQueueFull,
                                        deps_.handler->ModelLabel(task, *request));
          context->AddTrailingMetadata(kRetryPushbackKey, kRetryPushbackMs);
        }
        if (!status.ok()) {
          deps_.metrics->inflight().Decrement();
          reactor->Finish(ToGrpcStatus(status));
          return;
        }
        CallInfo call;
        call.deadline = context->deadline();
        call.is_cancelled = [context] { return context->IsCancelled(); };
        deps_.handler->Start(task, rpc, *request, received, started, std::move(call), response,
                             [this, context, reactor](FrameOutcome outcome) {
                               if (outcome.reason == RejectReason::kQueueFull) {
                                 context->AddTrailingMetadata(kRetryPushbackKey, kRetryPushbackMs);
                               }
                               deps_.metrics->inflight().Decrement();
                               reactor->Finish(ToGrpcStatus(outcome.status));
                             });
      },
      &refusal);
  if (!queued) {
    const absl::Status status = WorkerQueueRefusal(*deps_.pool, refusal);
    deps_.handler->CountUnhandled(rpc, status, RejectReason::kQueueFull);
    deps_.metrics->inflight().Decrement();
    context->AddTrailingMetadata(kRetryPushbackKey, kRetryPushbackMs);
    reactor->Finish(ToGrpcStatus(status));
  }
  return reactor;
}

grpc::ServerBidiReactor<v1::StreamRequest, v1::StreamResponse>* InferenceService::Stream(
    grpc::CallbackServerContext* context) {
  // gRPC's reactor contract: the service allocates the reactor; it deletes itself in OnDone().
  // An unauthorised stream is finished at once by the reactor.
  return new StreamReactor(context, deps_, Authorize(context, "Stream"));
}

grpc::ServerUnaryReactor* InferenceService::ListModels(grpc::CallbackServerContext* context,
                                                       const v1::ListModelsRequest* /*request*/,
                                                       v1::ListModelsResponse* response) {
  if (absl::Status s = Authorize(context, "ListModels"); !s.ok()) {
    grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
    reactor->Finish(ToGrpcStatus(s));
    return reactor;
  }
  *response = deps_.registry->List();
  deps_.metrics->CountRequest("all", "ListModels", grpc::StatusCode::OK);
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  reactor->Finish(grpc::Status::OK);
  return reactor;
}

grpc::ServerUnaryReactor* InferenceService::GetModelInfo(grpc::CallbackServerContext* context,
                                                         const v1::GetModelInfoRequest* request,
                                                         v1::ModelInfo* response) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  absl::Status status;
  std::string model = "unknown";
  if (absl::Status s = Authorize(context, "GetModelInfo"); !s.ok()) {
    reactor->Finish(ToGrpcStatus(s));
    return reactor;
  }
  if (request->name().empty()) {
    status = absl::InvalidArgumentError("name: required (see ListModels for loaded models)");
  } else if (auto servable = deps_.registry->Find(request->name(), request->version());
             servable.ok()) {
    *response = (*servable)->info();
    model = response->name();
  } else {
    status = servable.status();
  }
  if (!status.ok()) {
    deps_.metrics->CountRejected(absl::IsNotFound(status) ? RejectReason::kUnknownModel
                                                          : RejectReason::kInvalidParameters);
  }
  deps_.metrics->CountRequest(model, "GetModelInfo", ToGrpcCode(status.code()));
  reactor->Finish(ToGrpcStatus(status));
  return reactor;
}

absl::Status InferenceService::CheckSharedMemoryPeer(
    const grpc::CallbackServerContext& context) const {
  if (deps_.shared_memory == nullptr) {
    return absl::FailedPreconditionError(
        "shared memory is off on this server (start it with --shared-memory true)");
  }
  const std::string peer = context.peer();
  if (!IsSameHostPeer(peer)) {
    return absl::PermissionDeniedError(absl::StrCat(
        "shared memory is for clients on the server's host (Unix socket or loopback); peer is ",
        peer));
  }
  return absl::OkStatus();
}

grpc::ServerUnaryReactor* InferenceService::SharedMemoryCall(
    grpc::CallbackServerContext* context, absl::string_view rpc,
    absl::FunctionRef<absl::Status(SharedMemoryRegistry&)> operation) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  absl::Status status = Authorize(context, rpc);
  if (status.ok()) {
    status = CheckSharedMemoryPeer(*context);
    if (status.ok()) status = operation(*deps_.shared_memory);
    deps_.metrics->CountRequest("all", rpc, ToGrpcCode(status.code()));
  }
  reactor->Finish(ToGrpcStatus(status));
  return reactor;
}

grpc::ServerUnaryReactor* InferenceService::RegisterSharedMemory(
    grpc::CallbackServerContext* context, const v1::RegisterSharedMemoryRequest* request,
    v1::RegisterSharedMemoryResponse* /*response*/) {
  return SharedMemoryCall(context, "RegisterSharedMemory",
                          [request](SharedMemoryRegistry& r) { return r.Register(*request); });
}

grpc::ServerUnaryReactor* InferenceService::UnregisterSharedMemory(
    grpc::CallbackServerContext* context, const v1::UnregisterSharedMemoryRequest* request,
    v1::UnregisterSharedMemoryResponse* /*response*/) {
  return SharedMemoryCall(context, "UnregisterSharedMemory", [request](SharedMemoryRegistry& r) {
    return r.Unregister(request->name());
  });
}

}  // namespace dog::server
