#include "server/dog_server.h"

#include <chrono>
#include <cstdio>
#include <exception>
#include <string>
#include <thread>
#include <utility>

#include "absl/memory/memory.h"
#include "absl/strings/str_cat.h"
#include "grpcpp/ext/proto_server_reflection_plugin.h"
#include "grpcpp/health_check_service_interface.h"
#include "grpcpp/impl/server_builder_option.h"
#include "grpcpp/security/server_credentials.h"
#include "grpcpp/server_builder.h"
#include "server/registry_setup.h"
#include "server/tls_credentials.h"

namespace dog::server {
namespace {

// Server reflection on or off for one builder. gRPC's reflection library registers its plugin
// for every builder of the process at static initialisation; this option removes it (off) or
// makes sure exactly one is there (on).
class ReflectionOption final : public grpc::ServerBuilderOption {
 public:
  explicit ReflectionOption(bool enabled) : enabled_(enabled) {}
  void UpdateArguments(grpc::ChannelArguments* /*args*/) override {}
  void UpdatePlugins(std::vector<std::unique_ptr<grpc::ServerBuilderPlugin>>* plugins) override {
    const std::string name = grpc::reflection::ProtoServerReflectionPlugin().name();
    std::erase_if(*plugins, [&](const std::unique_ptr<grpc::ServerBuilderPlugin>& p) {
      return p->name() == name;
    });
    if (enabled_)
      plugins->push_back(std::make_unique<grpc::reflection::ProtoServerReflectionPlugin>());
  }

 private:
  bool enabled_;
};

void StderrLog(const std::string& line) {
  std::fprintf(stderr, "dogserve: %s\n", line.c_str());
  std::fflush(stderr);
}

}  // namespace

bool IsUnixSocketAddress(const std::string& address) {
  return address.starts_with("unix:") || address.starts_with("unix-abstract:");
}

std::string WithPort(const std::string& address, int port) {
  if (IsUnixSocketAddress(address)) return address;
  const std::size_t colon = address.rfind(':');
  const std::string host = colon == std::string::npos ? address : address.substr(0, colon);
  return absl::StrCat(host, ":", port);
}

absl::StatusOr<std::unique_ptr<DogServer>> DogServer::Start(const ServerConfig& config,
                                                            ModelManager::Logger log) {
  if (absl::Status s = CheckConfig(config); !s.ok()) return s;
  auto server = absl::WrapUnique(new DogServer());
  server->config_ = config;
  server->applied_ = config;
  server->log_ = log ? std::move(log) : ModelManager::Logger(StderrLog);
  server->metrics_ = std::make_unique<ServerMetrics>();
  absl::StatusOr<std::unique_ptr<ModelRegistry>> registry = BuildModelRegistry(config);
  if (!registry.ok()) return registry.status();
  server->registry_ = std::move(*registry);
  prometheus::Gauge* depth = &server->metrics_->queue_depth();
  server->pool_ = std::make_unique<WorkerPool>(
      config.workers, static_cast<std::size_t>(config.queue_size),
      [depth](std::size_t d) { depth->Set(static_cast<double>(d)); },
      std::chrono::milliseconds(config.max_queue_wait_ms));
  // Freed request buffers go back to the OS once no request is in flight (RSS returns to its
  // baseline after an overload; docs/reliability.md, "Overload").
  prometheus::Gauge* inflight = &server->metrics_->inflight();
  server->trimmer_ = std::make_unique<MemoryTrimmer>(std::chrono::seconds(5),
                                                     [inflight] { return inflight->Value() == 0; });
  server->lifecycle_ = std::make_unique<WorkerPool>(1, 16);
  server->auth_ = std::make_unique<Authorizer>();
  if (absl::Status s = server->auth_->Update(config); !s.ok()) {
    return absl::InvalidArgumentError(s.message());
  }
  WorkerPool* pool = server->pool_.get();
  server->manager_ = std::make_unique<ModelManager>(
      server->registry_.get(), server->metrics_.get(),
      [pool](absl::AnyInvocable<void() &&> task) { pool->Submit(std::move(task)); }, server->log_);
  // Every configured model is loaded and warmed up before the port opens.
  server->manager_->ApplyConfig(config);
  if (config.shared_memory) {
    // Regions are page-locked for the GPU when a model runs on one, so that their planes are
    // uploaded without a staging copy; a region that cannot be pinned still serves.
    ModelManager* manager = server->manager_.get();
    const auto log = server->log_;
    server->shared_memory_ = std::make_unique<SharedMemoryRegistry>(
        SharedMemoryRegistry::Limits{}, [manager, log](std::span<std::byte> bytes) {
          absl::StatusOr<std::unique_ptr<engine::HostMemoryPin>> pin =
              manager->PinHostMemory(bytes);
          if (!pin.ok()) {
            log(absl::StrCat("shared memory: not page-locked (", pin.status().message(),
                             "); its planes are staged"));
          }
          return pin;
        });
  }
  server->handler_ = std::make_unique<InferenceHandler>(*server->registry_, *server->metrics_,
                                                        server->shared_memory_.get());
  if (absl::Status s = server->StartGrpc(); !s.ok()) return s;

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
  server->RefreshHealth();
  DogServer* raw = server.get();
  server->manager_->SetOnChange([raw] { raw->RefreshHealth(); });
  return server;
}

absl::Status DogServer::StartGrpc() {
  ServiceDeps deps;
  deps.registry = registry_.get();
  deps.handler = handler_.get();
  deps.pool = pool_.get();
  deps.metrics = metrics_.get();
  deps.auth = auth_.get();
  deps.stream_window = config_.stream_window;
  deps.max_queue_wait = std::chrono::milliseconds(config_.max_queue_wait_ms);
  deps.shared_memory = shared_memory_.get();
  service_ = std::make_unique<InferenceService>(deps);
  AdminDeps admin;
  admin.manager = manager_.get();
  admin.auth = auth_.get();
  admin.metrics = metrics_.get();
  admin.lifecycle = lifecycle_.get();
  admin.reload_config = [this] { return ReloadConfig(); };
  admin_ = std::make_unique<AdminService>(std::move(admin));

  absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> credentials =
      ServerCredentialsFor(config_);
  if (!credentials.ok()) return credentials.status();
  // Process-wide switch of gRPC; must precede BuildAndStart.
  grpc::EnableDefaultHealthCheckService(true);
  grpc::ServerBuilder builder;
  builder.SetOption(std::make_unique<ReflectionOption>(config_.reflection));
  int bound_port = 0;
  builder.AddListeningPort(config_.listen, *credentials, &bound_port);
  builder.RegisterService(service_.get());
  builder.RegisterService(admin_.get());
  builder.SetMaxReceiveMessageSize(config_.max_receive_mib * (1 << 20));
  server_ = builder.BuildAndStart();
  if (server_ == nullptr || bound_port == 0) {
    return absl::UnavailableError(
        absl::StrCat("cannot serve gRPC on ", config_.listen, " (address in use or invalid)"));
  }
  port_ = IsUnixSocketAddress(config_.listen) ? 0 : bound_port;
  address_ = WithPort(config_.listen, bound_port);
  return absl::OkStatus();
}

void DogServer::RefreshHealth() {
  std::lock_guard<std::mutex> lock(health_mu_);
  grpc::HealthCheckServiceInterface* health =
      server_ == nullptr ? nullptr : server_->GetHealthCheckService();
  if (health == nullptr) return;
  health->SetServingStatus("", true);
  health->SetServingStatus(kServiceName, true);
  health->SetServingStatus(kAdminServiceName, true);
  std::vector<std::string> served = registry_->Names();
  // Per device: "<model>@<device>" (e.g. "vgg_fcn32s@cuda:1") is SERVING while a served version
  // of the model runs there.
  for (const std::shared_ptr<const Servable>& servable : registry_->All()) {
    for (const std::string& device : servable->info().devices()) {
      served.push_back(absl::StrCat(servable->info().name(), "@", device));
    }
  }
  for (const std::string& name : manager_->KnownNames()) health_names_.insert(name);
  for (const std::string& name : served) health_names_.insert(name);
  // Names never served (failed loads) and names unloaded are NOT_SERVING; SERVING needs a version.
  for (const std::string& name : health_names_) {
    const bool up = std::find(served.begin(), served.end(), name) != served.end();
    health->SetServingStatus(name, up);
  }
}

absl::StatusOr<std::vector<v1::ModelStatus>> DogServer::ReloadConfig() {
  std::lock_guard<std::mutex> lock(reload_mu_);
  absl::StatusOr<ServerConfig> next = RereadConfig(applied_);
  if (!next.ok()) {
    log_(absl::StrCat("config reload failed, keeping the running config: ",
                      next.status().message()));
    return next.status();
  }
  if (absl::Status s = auth_->Update(*next); !s.ok()) {
    log_(absl::StrCat("config reload failed, keeping the running config: ", s.message()));
    return absl::InvalidArgumentError(s.message());
  }
  applied_ = *next;
  log_(absl::StrCat("config reloaded", applied_.config_path.empty()
                                           ? std::string()
                                           : absl::StrCat(" from ", applied_.config_path)));
  return manager_->ApplyConfig(applied_);
}

DogServer::~DogServer() { Shutdown(); }

void DogServer::Shutdown() {
  std::call_once(shutdown_once_, [this] {
    if (server_ != nullptr) {
      if (grpc::HealthCheckServiceInterface* health = server_->GetHealthCheckService()) {
        health->Shutdown();  // every service name NOT_SERVING, frozen
      }
      // Still serving: clients that watch health (the C++ client with round_robin does) stop
      // picking this server; a call that arrived after server_->Shutdown would be cancelled.
      if (config_.shutdown_grace_s > 0) {
        std::this_thread::sleep_for(std::chrono::duration<double>(config_.shutdown_grace_s));
      }
      const auto drain = std::chrono::duration_cast<std::chrono::system_clock::duration>(
          std::chrono::duration<double>(config_.drain_timeout_s));
      server_->Shutdown(std::chrono::system_clock::now() + drain);
    }
    if (lifecycle_ != nullptr) lifecycle_->Shutdown();
    // Model queues drain while the workers still run their post-processing.
    if (manager_ != nullptr) manager_->DrainAll();
    if (pool_ != nullptr) pool_->Shutdown();
    if (server_ != nullptr) server_->Wait();
  });
}

}  // namespace dog::server
