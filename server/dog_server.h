// A running dogserve instance: model registry, worker pool, the DogInference callback service,
// grpc.health.v1 (overall "", "dog.v1.DogInference" and one service name per loaded model), server
// reflection, and the Prometheus endpoint. Used by the dogserve binary and by in-process tests.
#ifndef DOG_SERVER_DOG_SERVER_H_
#define DOG_SERVER_DOG_SERVER_H_

#include <memory>
#include <mutex>
#include <string>

#include "absl/status/statusor.h"
#include "grpcpp/server.h"
#include "prometheus/exposer.h"
#include "server/config.h"
#include "server/inference_handler.h"
#include "server/inference_service.h"
#include "server/metrics.h"
#include "server/model_registry.h"
#include "server/worker_pool.h"

namespace dog::server {

inline constexpr char kServiceName[] = "dog.v1.DogInference";

class DogServer {
 public:
  // Builds the registry, binds both ports and starts serving; health is SERVING on return.
  // INVALID_ARGUMENT for a bad config, UNAVAILABLE when a port cannot be bound.
  static absl::StatusOr<std::unique_ptr<DogServer>> Start(const ServerConfig& config);
  ~DogServer();  // Shutdown()

  DogServer(const DogServer&) = delete;
  DogServer& operator=(const DogServer&) = delete;

  // Bound gRPC port (the real one when the config asked for port 0).
  int port() const { return port_; }
  // "host:port" of the gRPC listener with the bound port.
  const std::string& address() const { return address_; }
  // Bound metrics port; 0 when the endpoint is disabled.
  int metrics_port() const { return metrics_port_; }
  ServerMetrics& metrics() { return *metrics_; }
  const ServerConfig& config() const { return config_; }

  // Graceful stop, idempotent and thread-safe: every health service name goes NOT_SERVING, new
  // calls are refused, in-flight and queued work completes (calls still running after
  // drain_timeout_s are cancelled), then the workers stop.
  void Shutdown();

 private:
  DogServer() = default;

  ServerConfig config_;
  std::unique_ptr<ServerMetrics> metrics_;
  std::unique_ptr<ModelRegistry> registry_;
  std::unique_ptr<WorkerPool> pool_;
  std::unique_ptr<InferenceHandler> handler_;
  std::unique_ptr<InferenceService> service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<prometheus::Exposer> exposer_;
  int port_ = 0;
  int metrics_port_ = 0;
  std::string address_;
  std::once_flag shutdown_once_;
};

// Replaces the port of "host:port" (IPv6 "[::]:port" too).
std::string WithPort(const std::string& address, int port);

}  // namespace dog::server

#endif  // DOG_SERVER_DOG_SERVER_H_
