#include "server/admin_service.h"

#include <utility>

#include "server/status_map.h"

namespace dog::server {

grpc::ServerUnaryReactor* AdminService::Run(grpc::CallbackServerContext* context, const char* rpc,
                                            std::function<absl::Status()> op) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  auto finish = [this, reactor, rpc](const absl::Status& status) {
    deps_.metrics->CountRequest("all", rpc, ToGrpcCode(status.code()));
    reactor->Finish(ToGrpcStatus(status));
  };
  if (absl::Status s = deps_.auth->Check(*context, AuthScope::kAdmin); !s.ok()) {
    deps_.metrics->CountRejected(RejectReason::kUnauthenticated);
    finish(s);
    return reactor;
  }
  const bool queued =
      deps_.lifecycle->TrySubmit([op = std::move(op), finish]() mutable { finish(op()); });
  if (!queued) {
    finish(absl::UnavailableError("too many lifecycle operations waiting; retry later"));
  }
  return reactor;
}

grpc::ServerUnaryReactor* AdminService::LoadModel(grpc::CallbackServerContext* context,
                                                  const v1::LoadModelRequest* request,
                                                  v1::ModelStatus* response) {
  return Run(context, "LoadModel", [this, request, response]() -> absl::Status {
    absl::StatusOr<v1::ModelStatus> s = deps_.manager->Load(request->name(), request->version());
    if (!s.ok()) return s.status();
    *response = *std::move(s);
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* AdminService::UnloadModel(grpc::CallbackServerContext* context,
                                                    const v1::UnloadModelRequest* request,
                                                    v1::UnloadModelResponse* response) {
  return Run(context, "UnloadModel", [this, request, response]() -> absl::Status {
    auto s = deps_.manager->Unload(request->name(), request->version());
    if (!s.ok()) return s.status();
    for (v1::ModelStatus& m : *s) *response->add_unloaded() = std::move(m);
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* AdminService::ReloadModel(grpc::CallbackServerContext* context,
                                                    const v1::ReloadModelRequest* request,
                                                    v1::ReloadModelResponse* response) {
  return Run(context, "ReloadModel", [this, request, response]() -> absl::Status {
    auto s = deps_.manager->Reload(request->name(), request->version());
    if (!s.ok()) return s.status();
    for (v1::ModelStatus& m : *s) *response->add_reloaded() = std::move(m);
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* AdminService::ListLoaded(grpc::CallbackServerContext* context,
                                                   const v1::ListLoadedRequest* /*request*/,
                                                   v1::ListLoadedResponse* response) {
  return Run(context, "ListLoaded", [this, response]() -> absl::Status {
    for (v1::ModelStatus& m : deps_.manager->Statuses()) *response->add_models() = std::move(m);
    return absl::OkStatus();
  });
}

grpc::ServerUnaryReactor* AdminService::ReloadConfig(grpc::CallbackServerContext* context,
                                                     const v1::ReloadConfigRequest* /*request*/,
                                                     v1::ListLoadedResponse* response) {
  return Run(context, "ReloadConfig", [this, response]() -> absl::Status {
    auto s = deps_.reload_config();
    if (!s.ok()) return s.status();
    for (v1::ModelStatus& m : *s) *response->add_models() = std::move(m);
    return absl::OkStatus();
  });
}

}  // namespace dog::server
