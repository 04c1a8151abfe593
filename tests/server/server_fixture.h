// Shared set-up of the server tests: an in-process dogserve on 127.0.0.1 port 0, called through
// the real client library (DESIGN §8), plus request builders.
#ifndef DOG_TESTS_SERVER_SERVER_FIXTURE_H_
#define DOG_TESTS_SERVER_SERVER_FIXTURE_H_

#include <memory>
#include <optional>
#include <string>

#include "client/dog_client.h"
#include "core/grid/grid.h"
#include "core/grid/plane_codec.h"
#include "dog/v1/inference.pb.h"
#include "gtest/gtest.h"
#include "server/config.h"
#include "server/dog_server.h"

namespace dog::server::testing {

// Loopback, any free port, no metrics endpoint (tests read the registry directly), 2 workers.
ServerConfig TestConfig();

// A request carrying `grid` encoded as `dtype`.
v1::InferenceRequest RequestFor(const Grid& grid, PlaneDtype dtype = PlaneDtype::kFloat32);

class ServerTest : public ::testing::Test {
 protected:
  // Starts the server (fails the test on error) and connects a client.
  void StartServer(const ServerConfig& config = TestConfig());
  void TearDown() override;

  client::DogClient& client() { return *client_; }
  DogServer& server() { return *server_; }

  std::unique_ptr<DogServer> server_;
  std::optional<client::DogClient> client_;
};

}  // namespace dog::server::testing

#endif  // DOG_TESTS_SERVER_SERVER_FIXTURE_H_
