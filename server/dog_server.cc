#include "server/dog_server.h"

#include <chrono>
#include <exception>
#include <string>
#include <utility>

#include "absl/memory/memory.h"
#include "absl/strings/str_cat.h"
#include "grpcpp/ext/proto_server_reflection_plugin.h"
#include "grpcpp/health_check_service_interface.h"
#include "grpcpp/security/server_credentials.h"
#include "grpcpp/server_builder.h"
#include "server/registry_setup.h"

namespace dog::server {

std::string WithPort(const std::string& address, int port) {
  const std::size_t colon = address.rfind(':');
  const std::string host = colon == std::string::npos ? address : address.substr(0, colon);
  return absl::StrCat(host, ":", port);
}

absl::StatusOr<std::unique_ptr<DogServer>> DogServer::Start(const ServerConfig& config) {
  if (absl::Status s = CheckConfig(config); !s.ok()) return s;
  auto server = absl::WrapUnique(new DogServer());
  server->config_ = config;
  server->metrics_ = std::make_unique<ServerMetrics>();
  absl::StatusOr<std::unique_ptr<ModelRegistry>> registry = BuildModelRegistry(config);
  if (!registry.ok()) return registry.status();
  server->registry_ = std::move(*registry);
  prometheus::Gauge* depth = &server->metrics_->queue_depth();
  server->pool_ =
      std::make_unique<WorkerPool>(config.workers, static_cast<std::size_t>(config.queue_size),
                                   [depth](std::size_t d) { depth->Set(static_cast<double>(d)); });
  server->handler_ = std::make_unique<InferenceHandler>(*server->registry_, *server->metrics_);
  ServiceDeps deps;
  deps.registry = server->registry_.get();
  deps.handler = server->handler_.get();
  deps.pool = server->pool_.get();
  deps.metrics = server->metrics_.get();
  deps.stream_window = config.stream_window;
  server->service_ = std::make_unique<InferenceService>(deps);

  // Process-wide switches of gRPC; both must precede BuildAndStart.
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int bound_port = 0;
  builder.AddListeningPort(config.listen, grpc::InsecureServerCredentials(), &bound_port);
  builder.RegisterService(server->service_.get());
  builder.SetMaxReceiveMessageSize(config.max_receive_mib * (1 << 20));
  server->server_ = builder.BuildAndStart();
  if (server->server_ == nullptr || bound_port == 0) {
    return absl::UnavailableError(
        absl::StrCat("cannot serve gRPC on ", config.listen, " (address in use or invalid)"));
  }
  server->port_ = bound_port;
  server->address_ = WithPort(config.listen, bound_port);

  if (!config.metrics_listen.empty()) {
    try {
      server->exposer_ = std::make_unique<prometheus::Exposer>(config.metrics_listen, 2);
      server->exposer_->RegisterCollectable(server->metrics_->registry());
      const std::vector<int> ports = server->exposer_->GetListeningPorts();
      server->metrics_port_ = ports.empty() ? 0 : ports.front();
    } catch (const std::exception& e) {
      return absl::UnavailableError(
          absl::StrCat("cannot serve metrics on ", config.metrics_listen, ": ", e.what()));
    }
  }

  grpc::HealthCheckServiceInterface* health = server->server_->GetHealthCheckService();
  if (health != nullptr) {
    health->SetServingStatus("", true);
    health->SetServingStatus(kServiceName, true);
    for (const std::string& name : server->registry_->Names()) {
      health->SetServingStatus(name, true);
    }
  }
  return server;
}

DogServer::~DogServer() { Shutdown(); }

void DogServer::Shutdown() {
  std::call_once(shutdown_once_, [this] {
    if (server_ != nullptr) {
      if (grpc::HealthCheckServiceInterface* health = server_->GetHealthCheckService()) {
        health->Shutdown();  // every service name NOT_SERVING, frozen
      }
      const auto drain = std::chrono::duration_cast<std::chrono::system_clock::duration>(
          std::chrono::duration<double>(config_.drain_timeout_s));
      server_->Shutdown(std::chrono::system_clock::now() + drain);
    }
    if (pool_ != nullptr) pool_->Shutdown();
    if (server_ != nullptr) server_->Wait();
  });
}

}  // namespace dog::server
