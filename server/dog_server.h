// A running dogserve instance: model registry and manager (CNN models from the model
// repository, warmed up before SERVING), worker pool, the DogInference and DogAdmin callback
// services, grpc.health.v1 (overall "", "dog.v1.DogInference" and one service name per model:
// SERVING while at least one version of it is served, NOT_SERVING when it failed to load or was
// unloaded), server reflection (`reflection`), TLS/mTLS and bearer tokens, and the Prometheus
// endpoint. Used by the dogserve binary and by in-process tests.
#ifndef DOG_SERVER_DOG_SERVER_H_
#define DOG_SERVER_DOG_SERVER_H_

#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "grpcpp/server.h"
#include "prometheus/exposer.h"
#include "server/admin_service.h"
#include "server/auth.h"
#include "server/config.h"
#include "server/inference_handler.h"
#include "server/inference_service.h"
#include "server/memory_trimmer.h"
#include "server/metrics.h"
#include "server/model_manager.h"
#include "server/model_registry.h"
#include "server/shared_memory_registry.h"
#include "server/worker_pool.h"

namespace dog::server {

inline constexpr char kServiceName[] = "dog.v1.DogInference";
inline constexpr char kAdminServiceName[] = "dog.v1.DogAdmin";

class DogServer {
 public:
  // Builds the registry, loads and warms up the configured models (failures are reported and
  // not served), binds both ports and starts serving; health is SERVING on return.
  // INVALID_ARGUMENT for a bad config or unreadable TLS/token file, UNAVAILABLE when a port
  // cannot be bound. `log` receives one line per model event (default: stderr).
  static absl::StatusOr<std::unique_ptr<DogServer>> Start(const ServerConfig& config,
                                                          ModelManager::Logger log = nullptr);
  ~DogServer();  // Shutdown()

  DogServer(const DogServer&) = delete;
  DogServer& operator=(const DogServer&) = delete;

  // Bound gRPC port (the real one when the config asked for port 0); 0 on a Unix socket.
  int port() const { return port_; }
  // "host:port" of the gRPC listener with the bound port, or the "unix:PATH" it listens on.
  const std::string& address() const { return address_; }
  // Bound metrics port; 0 when the endpoint is disabled.
  int metrics_port() const { return metrics_port_; }
  ServerMetrics& metrics() { return *metrics_; }
  ModelManager& models() { return *manager_; }
  const ModelRegistry& registry() const { return *registry_; }
  // The config given to Start(); later re-reads change only what ReloadConfig() applies.
  const ServerConfig& config() const { return config_; }

  // SIGHUP / DogAdmin.ReloadConfig: re-reads the config file (and re-applies the command-line
  // flags), then updates the tokens, the default model and the models (ModelManager::
  // ApplyConfig). Listen addresses, TLS files and pool sizes need a restart. The error of a bad
  // file leaves everything as it was. Thread-safe; runs one at a time.
  absl::StatusOr<std::vector<v1::ModelStatus>> ReloadConfig();

  // Graceful stop, idempotent and thread-safe: every health service name goes NOT_SERVING, new
  // calls are refused, in-flight and queued work completes (calls still running after
  // drain_timeout_s are cancelled), then the model queues drain and the workers stop.
  void Shutdown();

 private:
  DogServer() = default;
  absl::Status StartGrpc();
  void RefreshHealth();

  ServerConfig config_;
  ModelManager::Logger log_;
  std::unique_ptr<ServerMetrics> metrics_;
  std::unique_ptr<ModelRegistry> registry_;
  std::unique_ptr<WorkerPool> pool_;
  std::unique_ptr<WorkerPool> lifecycle_;  // one thread: admin operations
  std::unique_ptr<Authorizer> auth_;
  std::unique_ptr<ModelManager> manager_;
  std::unique_ptr<SharedMemoryRegistry> shared_memory_;  // null: shared-memory off
  std::unique_ptr<InferenceHandler> handler_;
  std::unique_ptr<InferenceService> service_;
  std::unique_ptr<AdminService> admin_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<prometheus::Exposer> exposer_;
  std::unique_ptr<MemoryTrimmer> trimmer_;  // after pool_: stops before the pool goes
  int port_ = 0;
  int metrics_port_ = 0;
  std::string address_;
  std::mutex reload_mu_;  // serialises ReloadConfig; guards applied_
  ServerConfig applied_;  // the config last applied (Start or ReloadConfig)
  std::mutex health_mu_;  // serialises RefreshHealth; guards health_names_
  std::set<std::string> health_names_;
  std::once_flag shutdown_once_;
};

// Whether `address` names a Unix domain socket ("unix:PATH", "unix-abstract:NAME"), which gRPC
// serves for clients on the same host without the TCP loopback.
bool IsUnixSocketAddress(const std::string& address);

// Replaces the port of "host:port" (IPv6 "[::]:port" too); a Unix socket address is returned as
// it is (it has no port).
std::string WithPort(const std::string& address, int port);

}  // namespace dog::server

#endif  // DOG_SERVER_DOG_SERVER_H_
