#include "tests/server/server_fixture.h"

#include <chrono>
#include <utility>

#include "wire/grid_codec.h"

namespace dog::server::testing {

ServerConfig TestConfig() {
  ServerConfig config;
  config.listen = "127.0.0.1:0";
  config.metrics_listen = "";
  config.workers = 2;
  config.queue_size = 64;
  config.drain_timeout_s = 5;
  return config;
}

v1::InferenceRequest RequestFor(const Grid& grid, PlaneDtype dtype) {
  v1::InferenceRequest request;
  *request.mutable_grid() = wire::GridToProto(grid, dtype);
  return request;
}

void ServerTest::StartServer(const ServerConfig& config) {
  absl::StatusOr<std::unique_ptr<DogServer>> server = DogServer::Start(config);
  ASSERT_TRUE(server.ok()) << server.status();
  server_ = std::move(*server);
  client::ClientOptions options;
  options.deadline = std::chrono::milliseconds(20000);
  absl::StatusOr<client::DogClient> c = client::DogClient::Connect(server_->address(), options);
  ASSERT_TRUE(c.ok()) << c.status();
  client_.emplace(std::move(*c));
  ASSERT_TRUE(client_->WaitForConnected(std::chrono::milliseconds(5000)));
}

void ServerTest::TearDown() {
  client_.reset();
  if (server_ != nullptr) server_->Shutdown();
  server_.reset();
}

}  // namespace dog::server::testing
