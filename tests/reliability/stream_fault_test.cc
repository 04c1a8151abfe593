// Streams that end badly (docs/reliability.md, "Faults" and "Bad input"): empty streams, streams
// cancelled at once, clients that vanish (channel dropped, call cancelled) while frames are
// queued or being computed, clients that stop reading. In every case the server frees the
// stream's state — dog_stream_active, dog_inflight_requests and dog_queue_depth return to 0 — and
// keeps serving.
#include <algorithm>
#include <chrono>
#include <memory>
#include <string>
#include <thread>

#include "gmock/gmock.h"
#include "grpcpp/create_channel.h"
#include "gtest/gtest.h"
#include "tests/reliability/reliability_util.h"
#include "tests/server/server_fixture.h"
#include "tests/util/grid_builder.h"

namespace dog::server::testing {
namespace {

using ::testing::HasSubstr;

class StreamFaultTest : public ServerTest {
 protected:
  void SetUp() override {
    ServerConfig config = TestConfig();
    config.workers = 1;
    config.stream_window = 8;
    StartServer(config);
    small_ = RequestFor(dog::testing::MakeDemoGrid(16, 16, 1));
    // UINT8 on the wire (small), slow to compute: frames queue behind the single worker.
    large_ = RequestFor(dog::testing::MakeDemoGrid(700, 700, 2), PlaneDtype::kUint8);
  }
  static v1::StreamRequest Frame(uint64_t sequence, const v1::InferenceRequest& request) {
    v1::StreamRequest frame;
    frame.set_sequence(sequence);
    frame.set_task(v1::TASK_BASELINE);
    *frame.mutable_request() = request;
    return frame;
  }
  // The server holds nothing for finished streams.
  void ExpectIdle() {
    EXPECT_TRUE(WaitForMetric(server(), "dog_stream_active 0"));
    EXPECT_TRUE(WaitForMetric(server(), "dog_inflight_requests 0"));
    EXPECT_TRUE(WaitForMetric(server(), "dog_queue_depth 0"));
    EXPECT_TRUE(client().Baseline(small_).ok());
  }

  v1::InferenceRequest small_;
  v1::InferenceRequest large_;
};

TEST_F(StreamFaultTest, EmptyStreamFinishesOkWithoutAnswers) {
  absl::StatusOr<std::unique_ptr<client::StreamSession>> session = client().OpenStream();
  ASSERT_TRUE(session.ok());
  ASSERT_TRUE((*session)->WritesDone());
  EXPECT_FALSE((*session)->Read().has_value());
  EXPECT_TRUE((*session)->Finish().ok()) << (*session)->Finish();
  ExpectIdle();
}

TEST_F(StreamFaultTest, StreamCancelledBeforeAnyFrameEndsCancelled) {
  absl::StatusOr<std::unique_ptr<client::StreamSession>> session = client().OpenStream();
  ASSERT_TRUE(session.ok());
  (*session)->Cancel();
  EXPECT_FALSE((*session)->Read().has_value());
  EXPECT_EQ((*session)->Finish().code(), absl::StatusCode::kCancelled);
  ExpectIdle();
}

TEST_F(StreamFaultTest, FramesWithoutARequestOrGridAreAnsweredInBand) {
  absl::StatusOr<std::unique_ptr<client::StreamSession>> session = client().OpenStream();
  ASSERT_TRUE(session.ok());
  v1::StreamRequest empty;  // no task, no request
  empty.set_sequence(1);
  v1::StreamRequest no_request;
  no_request.set_sequence(2);
  no_request.set_task(v1::TASK_BASELINE);
  ASSERT_TRUE((*session)->Write(empty));
  ASSERT_TRUE((*session)->Write(no_request));
  ASSERT_TRUE((*session)->Write(Frame(3, small_)));
  (*session)->WritesDone();
  std::optional<v1::StreamResponse> r = (*session)->Read();
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status().code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_THAT(r->status().message(), HasSubstr("task: expected"));
  r = (*session)->Read();
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status().code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_EQ(r->status().message(), "grid: required field is missing");
  r = (*session)->Read();
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status().code(), 0) << r->status().message();
  EXPECT_FALSE((*session)->Read().has_value());
  EXPECT_TRUE((*session)->Finish().ok());
  ExpectIdle();
}

// A client whose process dies mid-stream: its channel goes away with the call open, frames
// queued on the server and one being computed.
TEST_F(StreamFaultTest, ClientThatVanishesMidStreamIsCleanedUp) {
  for (int round = 0; round < 3; ++round) {
    SCOPED_TRACE(round);
    {
      absl::StatusOr<client::DogClient> doomed = client::DogClient::Connect(server().address());
      ASSERT_TRUE(doomed.ok());
      absl::StatusOr<std::unique_ptr<client::StreamSession>> session = doomed->OpenStream();
      ASSERT_TRUE(session.ok());
      for (int i = 0; i < 8; ++i) ASSERT_TRUE((*session)->Write(Frame(i, large_)));
      ASSERT_TRUE(WaitForMetric(server(), "dog_stream_active 1"));
      // Leaves without WritesDone, Read or Finish: the session's destructor cancels, the
      // channel is destroyed with it.
    }
    ExpectIdle();
  }
}

// A client that keeps writing but never reads: the window (8 frames) stops the server reading
// more, and when the client finally cancels everything is released.
TEST_F(StreamFaultTest, ClientThatStopsReadingIsFlowControlledAndReleasedOnCancel) {
  absl::StatusOr<std::unique_ptr<client::StreamSession>> session = client().OpenStream();
  ASSERT_TRUE(session.ok());
  std::thread writer([&] {
    for (int i = 0; i < 200; ++i) {
      if (!(*session)->Write(Frame(i, small_))) break;  // blocks once flow control pushes back
    }
  });
  // Never more than the window in flight, however many frames were written.
  double most = 0;
  for (int i = 0; i < 50; ++i) {
    most = std::max(most, MetricValue(server(), "dog_inflight_requests"));
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_LE(most, 8.0);
  (*session)->Cancel();
  writer.join();
  while ((*session)->Read().has_value()) {
  }
  EXPECT_EQ((*session)->Finish().code(), absl::StatusCode::kCancelled);
  ExpectIdle();
}

// A stream whose deadline passes while frames are queued ends DEADLINE_EXCEEDED, cleanly.
TEST_F(StreamFaultTest, StreamDeadlinePassingMidStreamEndsTheCall) {
  absl::StatusOr<std::unique_ptr<client::StreamSession>> session =
      client().OpenStream(std::chrono::system_clock::now() + std::chrono::milliseconds(300));
  ASSERT_TRUE(session.ok());
  for (int i = 0; i < 8; ++i) {
    if (!(*session)->Write(Frame(i, large_))) break;
  }
  while ((*session)->Read().has_value()) {
  }
  EXPECT_EQ((*session)->Finish().code(), absl::StatusCode::kDeadlineExceeded);
  ExpectIdle();
}

}  // namespace
}  // namespace dog::server::testing
