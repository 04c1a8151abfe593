// Worker queue behaviour seen through the RPC: a full queue answers UNAVAILABLE with a retry hint,
// a deadline that passes in the queue is dropped without compute.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <initializer_list>
#include <string>
#include <thread>

#include "absl/strings/match.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/server/server_fixture.h"
#include "tests/util/grid_builder.h"

namespace dog::server::testing {
namespace {

using ::testing::HasSubstr;

class SchedulingTest : public ServerTest {
 protected:
  // Polls the exposition every 2 ms until it contains every one of `parts`; false once
  // `timeout` has passed without.
  bool WaitForMetrics(std::initializer_list<absl::string_view> parts,
                      std::chrono::milliseconds timeout = std::chrono::milliseconds(2000)) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (true) {
      const std::string text = server().metrics().SerializeText();
      if (std::all_of(parts.begin(), parts.end(),
                      [&](absl::string_view part) { return absl::StrContains(text, part); })) {
        return true;
      }
      if (std::chrono::steady_clock::now() > end) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
};

TEST_F(SchedulingTest, FullQueueIsUnavailableWithRetryHint) {
  ServerConfig config = TestConfig();
  config.workers = 1;
  config.queue_size = 1;
  StartServer(config);
  const v1::InferenceRequest long_frame =
      RequestFor(dog::testing::MakeDemoGrid(2000, 2000, 2), PlaneDtype::kUint8);
  const v1::InferenceRequest small_frame = RequestFor(dog::testing::MakeDemoGrid(16, 16, 1));
  // The only worker computes a long frame and a second frame fills the one-slot queue: a third
  // is refused. Where the long frame ends before the third call arrives (a loaded machine), the
  // third is queued and answered instead; the round proves nothing and runs again.
  int refusals = 0;
  for (int round = 0; round < 5 && refusals == 0; ++round) {
    std::atomic<bool> long_ok{false};
    std::atomic<bool> queued_ok{false};
    std::thread computing([&] { long_ok = client().Baseline(long_frame).ok(); });
    ASSERT_TRUE(WaitForMetrics({"dog_inflight_requests 1", "dog_queue_depth 0"}));
    std::thread queued([&] { queued_ok = client().Baseline(small_frame).ok(); });
    WaitForMetrics({"dog_queue_depth 1"});
    const absl::Status third = client().Baseline(small_frame).status();
    computing.join();
    queued.join();
    EXPECT_TRUE(long_ok);
    EXPECT_TRUE(queued_ok);
    if (third.ok()) continue;
    EXPECT_EQ(third.code(), absl::StatusCode::kUnavailable) << third;
    EXPECT_THAT(std::string(third.message()), HasSubstr("worker queue is full"));
    EXPECT_THAT(std::string(third.message()), HasSubstr("retry"));
    ++refusals;
  }
  EXPECT_EQ(refusals, 1);
  EXPECT_THAT(server().metrics().SerializeText(),
              HasSubstr("dog_rejected_requests_total{reason=\"queue_full\"} 1"));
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
