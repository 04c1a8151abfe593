// Worker queue behaviour seen through the RPC: a full queue answers UNAVAILABLE with a retry hint,
// a deadline that passes in the queue is dropped without compute.
#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/match.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/server/server_fixture.h"
#include "tests/util/grid_builder.h"

namespace dog::server::testing {
namespace {

using ::testing::HasSubstr;

class SchedulingTest : public ServerTest {};

TEST_F(SchedulingTest, FullQueueIsUnavailableWithRetryHint) {
  ServerConfig config = TestConfig();
  config.workers = 1;
  config.queue_size = 1;
  StartServer(config);
  const v1::InferenceRequest request =
      RequestFor(dog::testing::MakeDemoGrid(800, 800, 2), PlaneDtype::kUint8);
  constexpr int kCalls = 16;
  std::vector<absl::Status> results(kCalls);
  std::vector<std::thread> threads;
  for (int i = 0; i < kCalls; ++i) {
    threads.emplace_back([&, i] { results[i] = client().Baseline(request).status(); });
  }
  for (auto& t : threads) t.join();
  int ok = 0;
  int unavailable = 0;
  for (const absl::Status& s : results) {
    if (s.ok()) {
      ++ok;
    } else {
      EXPECT_EQ(s.code(), absl::StatusCode::kUnavailable) << s;
      EXPECT_THAT(std::string(s.message()), HasSubstr("worker queue is full"));
      EXPECT_THAT(std::string(s.message()), HasSubstr("retry"));
      ++unavailable;
    }
  }
  EXPECT_GE(ok, 1);
  EXPECT_GE(unavailable, 1);
  EXPECT_THAT(server().metrics().SerializeText(),
              HasSubstr("dog_rejected_requests_total{reason=\"queue_full\"} " +
                        std::to_string(unavailable)));
}

TEST_F(SchedulingTest, DeadlinePassedInQueueIsDroppedWithoutCompute) {
  ServerConfig config = TestConfig();
  config.workers = 1;
  StartServer(config);
  // A long frame occupies the only worker (a 1200 x 1200 frame took 25 ms on a 2-core machine,
  // too close to the short deadline below once the connection set-up is taken off it) ...
  const v1::InferenceRequest heavy =
      RequestFor(dog::testing::MakeDemoGrid(2000, 2000, 3), PlaneDtype::kUint8);
  std::atomic<bool> heavy_ok{false};
  std::thread blocker([&] { heavy_ok = client().Baseline(heavy).ok(); });
  // ... until it is being computed (queue empty, one in flight).
  for (int i = 0; i < 500; ++i) {
    const std::string text = server().metrics().SerializeText();
    if (absl::StrContains(text, "dog_inflight_requests 1") &&
        absl::StrContains(text, "dog_queue_depth 0")) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  // A short-deadline frame waits behind it and expires in the queue.
  client::ClientOptions options;
  options.deadline = std::chrono::milliseconds(20);
  absl::StatusOr<client::DogClient> hasty = client::DogClient::Connect(server().address(), options);
  ASSERT_TRUE(hasty.ok());
  ASSERT_TRUE(hasty->WaitForConnected(std::chrono::milliseconds(2000)));
  const absl::Status late =
      hasty->Baseline(RequestFor(dog::testing::MakeDemoGrid(16, 16, 1))).status();
  EXPECT_EQ(late.code(), absl::StatusCode::kDeadlineExceeded) << late;
  blocker.join();
  EXPECT_TRUE(heavy_ok);
  // The worker saw the passed deadline and did no work for it.
  for (int i = 0; i < 200; ++i) {
    if (absl::StrContains(server().metrics().SerializeText(), "reason=\"deadline_exceeded\"")) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const std::string text = server().metrics().SerializeText();
  EXPECT_THAT(text, HasSubstr("dog_rejected_requests_total{reason=\"deadline_exceeded\"} 1"));
  EXPECT_THAT(
      text,
      HasSubstr("dog_requests_total{code=\"OK\",model=\"nuss_baseline\",rpc=\"Baseline\"} 1"));
}

}  // namespace
}  // namespace dog::server::testing
