// dog.v1.DogInference on gRPC's callback API. Unary inference calls are queued on the worker
// pool (never computed on gRPC's callback threads); a full queue is answered UNAVAILABLE at
// once, a deadline that passed while queued DEADLINE_EXCEEDED and a cancelled call CANCELLED,
// both without doing the work. With max-queue-wait-ms a call is also refused UNAVAILABLE when
// the worker queue has a standing backlog (its oldest call waited longer) or when the call itself
// waited longer for a worker: admitted calls then wait at most that long. ListModels/GetModelInfo
// and the shared-memory registrations are cheap and answered inline. Every call is authorised first
// (auth.h, inference scope).
#ifndef DOG_SERVER_INFERENCE_SERVICE_H_
#define DOG_SERVER_INFERENCE_SERVICE_H_

#include <chrono>

#include "absl/functional/function_ref.h"
#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "dog/v1/inference.grpc.pb.h"
#include "server/auth.h"
#include "server/inference_handler.h"
#include "server/metrics.h"
#include "server/model_registry.h"
#include "server/shared_memory_registry.h"
#include "server/stage_clock.h"
#include "server/worker_pool.h"

namespace dog::server {

// What the service and its stream reactors share; all outlive the gRPC server.
struct ServiceDeps {
  const ModelRegistry* registry = nullptr;
  const InferenceHandler* handler = nullptr;
  WorkerPool* pool = nullptr;
  ServerMetrics* metrics = nullptr;
  const Authorizer* auth = nullptr;  // inference scope checked first on every call
  int stream_window = 8;
  // max-queue-wait-ms: longest wait for a worker before a call is answered UNAVAILABLE; 0: none.
  std::chrono::microseconds max_queue_wait{0};
  // Regions of local clients (shared-memory: true); null: RegisterSharedMemory is refused.
  SharedMemoryRegistry* shared_memory = nullptr;
};

// Whether a gRPC peer string (ServerContext::peer()) is on this host: a Unix socket
// ("unix:...") or a loopback address ("ipv4:127.x.y.z:port", "ipv6:[::1]:port").
bool IsSameHostPeer(absl::string_view peer);

// The UNAVAILABLE answer for a call the worker pool refused (`refusal` from TrySubmit).
absl::Status WorkerQueueRefusal(const WorkerPool& pool, const WorkerPool::Refusal& refusal);
// The UNAVAILABLE answer for a call that waited `waited_us` (> max wait) for a worker.
absl::Status WorkerWaitRefusal(const WorkerPool& pool, double waited_us);

class InferenceService final : public v1::DogInference::CallbackService {
 public:
  explicit InferenceService(const ServiceDeps& deps) : deps_(deps) {}

  grpc::ServerUnaryReactor* Segment(grpc::CallbackServerContext* context,
                                    const v1::InferenceRequest* request,
                                    v1::InferenceResponse* response) override;
  grpc::ServerUnaryReactor* Orient(grpc::CallbackServerContext* context,
                                   const v1::InferenceRequest* request,
                                   v1::InferenceResponse* response) override;
  grpc::ServerUnaryReactor* Baseline(grpc::CallbackServerContext* context,
                                     const v1::InferenceRequest* request,
                                     v1::InferenceResponse* response) override;
  grpc::ServerBidiReactor<v1::StreamRequest, v1::StreamResponse>* Stream(
      grpc::CallbackServerContext* context) override;
  grpc::ServerUnaryReactor* ListModels(grpc::CallbackServerContext* context,
                                       const v1::ListModelsRequest* request,
                                       v1::ListModelsResponse* response) override;
  grpc::ServerUnaryReactor* GetModelInfo(grpc::CallbackServerContext* context,
                                         const v1::GetModelInfoRequest* request,
                                         v1::ModelInfo* response) override;
  grpc::ServerUnaryReactor* RegisterSharedMemory(
      grpc::CallbackServerContext* context, const v1::RegisterSharedMemoryRequest* request,
      v1::RegisterSharedMemoryResponse* response) override;
  grpc::ServerUnaryReactor* UnregisterSharedMemory(
      grpc::CallbackServerContext* context, const v1::UnregisterSharedMemoryRequest* request,
      v1::UnregisterSharedMemoryResponse* response) override;

 private:
  grpc::ServerUnaryReactor* Unary(v1::Task task, absl::string_view rpc,
                                  grpc::CallbackServerContext* context,
                                  const v1::InferenceRequest* request,
                                  v1::InferenceResponse* response);

  // OK when `context`'s peer may use shared memory: the setting is on (else FAILED_PRECONDITION)
  // and the peer is on this host, a Unix socket or loopback (else PERMISSION_DENIED).
  absl::Status CheckSharedMemoryPeer(const grpc::CallbackServerContext& context) const;
  // A shared-memory RPC: authorised, peer-checked, `operation` run on the registry, counted
  // under `rpc` (model "all"), answered inline.
  grpc::ServerUnaryReactor* SharedMemoryCall(
      grpc::CallbackServerContext* context, absl::string_view rpc,
      absl::FunctionRef<absl::Status(SharedMemoryRegistry&)> operation);

  // OK, or the auth failure after counting it under `rpc`.
  absl::Status Authorize(grpc::CallbackServerContext* context, absl::string_view rpc);

  ServiceDeps deps_;
};

// The retry hint attached to queue-full answers (trailing metadata, milliseconds), honoured by
// gRPC clients with a retry policy.
inline constexpr char kRetryPushbackKey[] = "grpc-retry-pushback-ms";
inline constexpr char kRetryPushbackMs[] = "50";

}  // namespace dog::server

#endif  // DOG_SERVER_INFERENCE_SERVICE_H_
