// A frame still waiting in a model's batching queue when its model is unloaded or reloaded: the
// frame's answer then holds the last reference to the old servable. That answer used to run on
// the servable's own session thread, whose destructor joins that thread: std::system_error
// (EDEADLK), std::terminate, dogserve gone (found by scripts/soak.py, docs/reliability.md
// "Soak"). The frame is made to wait deterministically: the batch fills for 300 ms and the
// frame's deadline is 100 ms, so the session drops it after the model left the registry.
#include <chrono>
#include <string>
#include <thread>

#include "client/admin_client.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/reliability/reliability_util.h"
#include "tests/server/model_repo.h"
#include "tests/server/server_fixture.h"

namespace dog::server::testing {
namespace {

class UnloadRaceTest : public ServerTest, public ::testing::WithParamInterface<const char*> {};

TEST_P(UnloadRaceTest, FrameAnsweredAfterItsModelLeftTheRegistryKeepsTheServerAlive) {
  const std::string operation = GetParam();
  ModelRepo repo;
  repo.Add("m", "1", "vgg_fcn32s");
  StartServer(CnnConfig(repo, {Spec("m", /*max_batch=*/4, /*max_queue_delay_us=*/300000)}));
  client::AdminClient admin(client());
  client::ClientOptions hasty_options;
  hasty_options.deadline = std::chrono::milliseconds(100);
  absl::StatusOr<client::DogClient> hasty =
      client::DogClient::Connect(server().address(), hasty_options);
  ASSERT_TRUE(hasty.ok());
  v1::InferenceRequest request = RequestFor(FixtureGrid(1));
  request.set_model_name("m");
  for (int round = 0; round < 2; ++round) {
    SCOPED_TRACE(round);
    absl::Status doomed;
    std::thread caller([&] { doomed = hasty->Segment(request).status(); });
    ASSERT_TRUE(WaitForMetric(server(), "dog_model_queue_depth{model=\"m\"} 1"));
    if (operation == std::string("unload")) {
      ASSERT_TRUE(admin.UnloadModel("m").ok());
    } else {
      ASSERT_TRUE(admin.ReloadModel("m").ok());
    }
    caller.join();
    EXPECT_EQ(doomed.code(), absl::StatusCode::kDeadlineExceeded) << doomed;
    // The old copy's session dropped the frame and the answer released the copy.
    EXPECT_TRUE(
        WaitForMetric(server(), absl::StrCat("dog_requests_total{code=\"DEADLINE_EXCEEDED\","
                                             "model=\"m\",rpc=\"Segment\"} ",
                                             round + 1)));
    EXPECT_TRUE(client().Baseline(RequestFor(FixtureGrid(2))).ok());
    if (operation == std::string("unload")) ASSERT_TRUE(admin.LoadModel("m", "1").ok());
  }
  EXPECT_TRUE(client().Segment(request).ok());
}

INSTANTIATE_TEST_SUITE_P(UnloadAndReload, UnloadRaceTest, ::testing::Values("unload", "reload"));

}  // namespace
}  // namespace dog::server::testing
