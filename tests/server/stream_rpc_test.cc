// Stream: per-frame status in request order, in-band errors, continuation, unavailable tasks.
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/match.h"
#include "core/baseline/nuss_baseline.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/server/server_fixture.h"
#include "tests/util/grid_builder.h"
#include "wire/response_codec.h"

namespace dog::server::testing {
namespace {

using ::testing::HasSubstr;

v1::StreamRequest Frame(uint64_t sequence, v1::Task task, const v1::InferenceRequest& request) {
  v1::StreamRequest frame;
  frame.set_sequence(sequence);
  frame.set_task(task);
  *frame.mutable_request() = request;
  return frame;
}

std::string CoreLabels(const Grid& grid) {
  std::vector<uint8_t> labels(grid.cell_count());
  EXPECT_TRUE(ClassifyBaseline(grid, BaselineParams{}, labels).ok());
  return wire::LabelsToBytes(labels);
}

class StreamRpcTest : public ServerTest {
 protected:
  void SetUp() override { StartServer(); }
};

TEST_F(StreamRpcTest, BadFramesAreAnsweredInBandAndTheStreamContinues) {
  const Grid grid_a = dog::testing::MakeDemoGrid(80, 80, 1);
  const Grid grid_b = dog::testing::MakeDemoGrid(60, 90, 2);
  v1::InferenceRequest missing_plane = RequestFor(grid_a);
  missing_plane.mutable_grid()->clear_var_vx();
  std::vector<v1::StreamRequest> frames = {
      Frame(10, v1::TASK_BASELINE, RequestFor(grid_a)),
      Frame(11, v1::TASK_BASELINE, missing_plane),
      Frame(12, v1::TASK_SEGMENT, RequestFor(grid_a)),
      Frame(13, v1::TASK_BASELINE, RequestFor(grid_b)),
      Frame(14, v1::TASK_UNSPECIFIED, RequestFor(grid_b)),
      Frame(15, v1::TASK_ORIENT, RequestFor(grid_b)),
      Frame(16, v1::TASK_BASELINE, RequestFor(grid_a)),
  };
  absl::StatusOr<std::unique_ptr<client::StreamSession>> session = client().OpenStream();
  ASSERT_TRUE(session.ok()) << session.status();
  std::thread writer([&] {
    for (const auto& f : frames) ASSERT_TRUE((*session)->Write(f));
    (*session)->WritesDone();
  });
  std::vector<v1::StreamResponse> responses;
  while (auto r = (*session)->Read()) responses.push_back(*std::move(r));
  writer.join();
  EXPECT_TRUE((*session)->Finish().ok()) << (*session)->Finish();

  ASSERT_EQ(responses.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(responses[i].sequence(), frames[i].sequence()) << "responses out of order";
  }
  EXPECT_EQ(responses[0].status().code(), 0);
  EXPECT_EQ(responses[0].response().labels(), CoreLabels(grid_a));
  EXPECT_EQ(responses[1].status().code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_EQ(responses[1].status().message(), "grid.var_vx: required plane is missing");
  EXPECT_FALSE(responses[1].has_response());
  EXPECT_EQ(responses[2].status().code(), static_cast<int>(grpc::StatusCode::UNAVAILABLE));
  EXPECT_THAT(responses[2].status().message(), HasSubstr("no segmentation model is loaded"));
  EXPECT_EQ(responses[3].status().code(), 0);
  EXPECT_EQ(responses[3].response().labels(), CoreLabels(grid_b));
  EXPECT_EQ(responses[3].response().rows(), 60u);
  EXPECT_EQ(responses[4].status().code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_THAT(responses[4].status().message(), HasSubstr("task"));
  EXPECT_EQ(responses[5].status().code(), static_cast<int>(grpc::StatusCode::UNAVAILABLE));
  EXPECT_THAT(responses[5].status().message(), HasSubstr("no orientation model is loaded"));
  EXPECT_EQ(responses[6].status().code(), 0);
  EXPECT_EQ(responses[6].response().labels(), CoreLabels(grid_a));
}

TEST_F(StreamRpcTest, ManyFramesKeepRequestOrderBeyondTheWindow) {
  TearDown();
  ServerConfig config = TestConfig();
  config.workers = 3;
  config.stream_window = 4;
  StartServer(config);
  // Alternating sizes so that later frames often finish before earlier ones.
  const Grid big = dog::testing::MakeDemoGrid(300, 300, 3);
  const Grid small = dog::testing::MakeDemoGrid(20, 20, 4);
  const v1::InferenceRequest big_request = RequestFor(big);
  const v1::InferenceRequest small_request = RequestFor(small);
  constexpr int kFrames = 40;
  absl::StatusOr<std::unique_ptr<client::StreamSession>> session = client().OpenStream();
  ASSERT_TRUE(session.ok()) << session.status();
  std::thread writer([&] {
    for (int i = 0; i < kFrames; ++i) {
      ASSERT_TRUE((*session)->Write(
          Frame(1000 + i, v1::TASK_BASELINE, i % 2 == 0 ? big_request : small_request)));
    }
    (*session)->WritesDone();
  });
  int n = 0;
  while (auto r = (*session)->Read()) {
    EXPECT_EQ(r->sequence(), static_cast<uint64_t>(1000 + n));
    EXPECT_EQ(r->status().code(), 0) << r->status().message();
    EXPECT_EQ(r->response().rows(), n % 2 == 0 ? 300u : 20u);
    ++n;
  }
  writer.join();
  EXPECT_EQ(n, kFrames);
  EXPECT_TRUE((*session)->Finish().ok());
}

TEST_F(StreamRpcTest, LatestWinsSkipsQueuedFramesButAnswersEveryOne) {
  TearDown();
  ServerConfig config = TestConfig();
  config.workers = 1;
  config.stream_window = 32;
  StartServer(config);
  // A long first frame keeps the only worker busy while the small ones behind it arrive, so
  // frames queue however slowly the writer runs next to other tests.
  const v1::InferenceRequest long_frame =
      RequestFor(dog::testing::MakeDemoGrid(2000, 2000, 5), PlaneDtype::kUint8);
  const v1::InferenceRequest small_frame =
      RequestFor(dog::testing::MakeDemoGrid(64, 64, 5), PlaneDtype::kUint8);
  constexpr int kFrames = 24;
  absl::StatusOr<std::unique_ptr<client::StreamSession>> session = client().OpenStream();
  ASSERT_TRUE(session.ok()) << session.status();
  for (int i = 0; i < kFrames; ++i) {
    v1::StreamRequest frame = Frame(i, v1::TASK_BASELINE, i == 0 ? long_frame : small_frame);
    frame.set_latest_wins(true);
    ASSERT_TRUE((*session)->Write(frame));
  }
  (*session)->WritesDone();
  int n = 0;
  int superseded = 0;
  int last_code = -1;
  while (auto r = (*session)->Read()) {
    EXPECT_EQ(r->sequence(), static_cast<uint64_t>(n));
    if (r->status().code() == static_cast<int>(grpc::StatusCode::ABORTED)) {
      EXPECT_THAT(r->status().message(), HasSubstr("superseded"));
      ++superseded;
    } else {
      EXPECT_EQ(r->status().code(), 0) << r->status().message();
    }
    last_code = r->status().code();
    ++n;
  }
  EXPECT_EQ(n, kFrames);
  EXPECT_EQ(last_code, 0);   // the newest frame is never superseded
  EXPECT_GT(superseded, 0);  // small frames waited behind the long frame 0
  EXPECT_TRUE((*session)->Finish().ok());
}

// Bursts of latest_wins frames on one worker: the superseded frames are answered (and their
// slots written and released) while their compute tasks still wait in the worker queue. Those
// tasks must not touch released slots (a use-after-free that crashed dogserve in the soak run,
// docs/reliability.md "Soak"; AddressSanitizer reports it here without the fix).
TEST_F(StreamRpcTest, LatestWinsBurstsKeepAnsweringEveryFrame) {
  TearDown();
  ServerConfig config = TestConfig();
  config.workers = 1;
  config.stream_window = 16;
  StartServer(config);
  const v1::InferenceRequest request =
      RequestFor(dog::testing::MakeDemoGrid(300, 300, 6), PlaneDtype::kUint8);
  for (int round = 0; round < 20; ++round) {
    absl::StatusOr<std::unique_ptr<client::StreamSession>> session = client().OpenStream();
    ASSERT_TRUE(session.ok());
    for (int i = 0; i < 16; ++i) {
      v1::StreamRequest frame = Frame(i, v1::TASK_BASELINE, request);
      frame.set_latest_wins(true);
      ASSERT_TRUE((*session)->Write(frame));
    }
    (*session)->WritesDone();
    int n = 0;
    while (auto r = (*session)->Read()) {
      EXPECT_EQ(r->sequence(), static_cast<uint64_t>(n));
      ++n;
    }
    EXPECT_EQ(n, 16);
    EXPECT_TRUE((*session)->Finish().ok());
  }
}

TEST_F(StreamRpcTest, StreamGaugeFollowsOpenStreams) {
  absl::StatusOr<std::unique_ptr<client::StreamSession>> session = client().OpenStream();
  ASSERT_TRUE(session.ok());
  ASSERT_TRUE((*session)->Write(
      Frame(1, v1::TASK_BASELINE, RequestFor(dog::testing::MakeDemoGrid(16, 16, 1)))));
  ASSERT_TRUE((*session)->Read().has_value());
  EXPECT_THAT(server().metrics().SerializeText(), HasSubstr("dog_stream_active 1"));
  (*session)->WritesDone();
  EXPECT_FALSE((*session)->Read().has_value());
  EXPECT_TRUE((*session)->Finish().ok());
  session->reset();
  // OnDone runs shortly after the call completes on the server.
  for (int i = 0; i < 100; ++i) {
    if (absl::StrContains(server().metrics().SerializeText(), "dog_stream_active 0")) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_THAT(server().metrics().SerializeText(), HasSubstr("dog_stream_active 0"));
}

}  // namespace
}  // namespace dog::server::testing
