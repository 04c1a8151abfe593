// dog.v1.DogAdmin on gRPC's callback API: LoadModel, UnloadModel, ReloadModel, ListLoaded,
// ReloadConfig. Every call is authorised first (admin scope, auth.h); the slow ones (loading and
// warming up models) run on the server's lifecycle thread, never on gRPC's callback threads, one
// at a time. Counted in dog_requests_total{model="all", rpc=..., code=...}.
#ifndef DOG_SERVER_ADMIN_SERVICE_H_
#define DOG_SERVER_ADMIN_SERVICE_H_

#include <functional>
#include <vector>

#include "absl/status/statusor.h"
#include "dog/v1/admin.grpc.pb.h"
#include "server/auth.h"
#include "server/metrics.h"
#include "server/model_manager.h"
#include "server/worker_pool.h"

namespace dog::server {

struct AdminDeps {
  ModelManager* manager = nullptr;
  const Authorizer* auth = nullptr;
  ServerMetrics* metrics = nullptr;
  WorkerPool* lifecycle = nullptr;  // runs the operations
  // Re-reads the config file and applies it (DogServer::ReloadConfig).
  std::function<absl::StatusOr<std::vector<v1::ModelStatus>>()> reload_config;
};

class AdminService final : public v1::DogAdmin::CallbackService {
 public:
  explicit AdminService(AdminDeps deps) : deps_(std::move(deps)) {}

  grpc::ServerUnaryReactor* LoadModel(grpc::CallbackServerContext* context,
                                      const v1::LoadModelRequest* request,
                                      v1::ModelStatus* response) override;
  grpc::ServerUnaryReactor* UnloadModel(grpc::CallbackServerContext* context,
                                        const v1::UnloadModelRequest* request,
                                        v1::UnloadModelResponse* response) override;
  grpc::ServerUnaryReactor* ReloadModel(grpc::CallbackServerContext* context,
                                        const v1::ReloadModelRequest* request,
                                        v1::ReloadModelResponse* response) override;
  grpc::ServerUnaryReactor* ListLoaded(grpc::CallbackServerContext* context,
                                       const v1::ListLoadedRequest* request,
                                       v1::ListLoadedResponse* response) override;
  grpc::ServerUnaryReactor* ReloadConfig(grpc::CallbackServerContext* context,
                                         const v1::ReloadConfigRequest* request,
                                         v1::ListLoadedResponse* response) override;

 private:
  // Authorises, then runs `op` on the lifecycle thread and finishes the call with its status.
  grpc::ServerUnaryReactor* Run(grpc::CallbackServerContext* context, const char* rpc,
                                std::function<absl::Status()> op);

  AdminDeps deps_;
};

}  // namespace dog::server

#endif  // DOG_SERVER_ADMIN_SERVICE_H_
