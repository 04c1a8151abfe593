// Stream with CNN models: any task per frame in request order with in-band errors, answers equal
// to the unary ones, and latest_wins dropping frames that wait in the model's batching queue.
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/match.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/server/model_repo.h"
#include "tests/server/server_fixture.h"
#include "tests/util/grid_builder.h"

namespace dog::server::testing {
namespace {

using ::testing::HasSubstr;

v1::StreamRequest Frame(uint64_t sequence, v1::Task task, const v1::InferenceRequest& request,
                        bool latest_wins = false) {
  v1::StreamRequest frame;
  frame.set_sequence(sequence);
  frame.set_task(task);
  *frame.mutable_request() = request;
  frame.set_latest_wins(latest_wins);
  return frame;
}

class StreamCnnTest : public ServerTest {
 protected:
  std::vector<v1::StreamResponse> RunStream(const std::vector<v1::StreamRequest>& frames) {
    absl::StatusOr<std::unique_ptr<client::StreamSession>> session = client().OpenStream();
    EXPECT_TRUE(session.ok()) << session.status();
    std::thread writer([&] {
      for (const auto& f : frames) EXPECT_TRUE((*session)->Write(f));
      (*session)->WritesDone();
    });
    std::vector<v1::StreamResponse> responses;
    while (auto r = (*session)->Read()) responses.push_back(*std::move(r));
    writer.join();
    EXPECT_TRUE((*session)->Finish().ok());
    return responses;
  }
  ModelRepo repo_;
};

TEST_F(StreamCnnTest, AnyTaskPerFrameInOrderWithInBandErrors) {
  repo_.Add("orient", "1", "vgg_fcn32s_orient");
  StartServer(CnnConfig(repo_, {Spec("orient", 4, 2000)}));
  v1::InferenceRequest good = RequestFor(FixtureGrid(5));
  v1::InferenceRequest wrong_size = RequestFor(dog::testing::MakeDemoGrid(32, 32, 1));
  v1::InferenceRequest unknown = good;
  unknown.set_model_name("nope");
  const std::vector<v1::StreamRequest> frames = {
      Frame(1, v1::TASK_SEGMENT, good),   Frame(2, v1::TASK_ORIENT, good),
      Frame(3, v1::TASK_BASELINE, good),  Frame(4, v1::TASK_SEGMENT, wrong_size),
      Frame(5, v1::TASK_ORIENT, unknown), Frame(6, v1::TASK_ORIENT, good)};
  const std::vector<v1::StreamResponse> responses = RunStream(frames);
  ASSERT_EQ(responses.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(responses[i].sequence(), frames[i].sequence());
  }
  const int ok = static_cast<int>(grpc::StatusCode::OK);
  EXPECT_EQ(responses[0].status().code(), ok);
  EXPECT_EQ(responses[0].response().task(), v1::TASK_SEGMENT);
  EXPECT_EQ(responses[1].response().task(), v1::TASK_ORIENT);
  EXPECT_EQ(responses[2].response().model_name(), "nuss_baseline");
  EXPECT_EQ(responses[3].status().code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  EXPECT_THAT(responses[3].status().message(), HasSubstr("serves 60 x 90 grids"));
  EXPECT_FALSE(responses[3].has_response());
  EXPECT_EQ(responses[4].status().code(), static_cast<int>(grpc::StatusCode::NOT_FOUND));
  EXPECT_EQ(responses[5].status().code(), ok);
  // Stream answers equal the unary ones.
  const absl::StatusOr<v1::InferenceResponse> unary = client().Orient(good);
  ASSERT_TRUE(unary.ok());
  EXPECT_EQ(responses[5].response().labels(), unary->labels());
  EXPECT_EQ(responses[5].response().dynamic_probability().data(),
            unary->dynamic_probability().data());
  ASSERT_EQ(responses[5].response().objects_size(), unary->objects_size());
  for (int k = 0; k < unary->objects_size(); ++k) {
    EXPECT_EQ(responses[5].response().objects(k).heading_cnn_rad(),
              unary->objects(k).heading_cnn_rad());
  }
}

TEST_F(StreamCnnTest, LatestWinsDropsFramesWaitingInTheModelQueue) {
  repo_.Add("seg", "1", "vgg_fcn32s");
  // A batch waits up to 400 ms to fill: the first frames are still queued when the last arrives.
  StartServer(CnnConfig(repo_, {Spec("seg", 8, 400'000)}));
  const v1::InferenceRequest request = RequestFor(FixtureGrid(6));
  const std::vector<v1::StreamRequest> frames = {Frame(1, v1::TASK_SEGMENT, request, true),
                                                 Frame(2, v1::TASK_SEGMENT, request, true),
                                                 Frame(3, v1::TASK_SEGMENT, request, true)};
  const std::vector<v1::StreamResponse> responses = RunStream(frames);
  ASSERT_EQ(responses.size(), 3u);
  const int aborted = static_cast<int>(grpc::StatusCode::ABORTED);
  EXPECT_EQ(responses[0].status().code(), aborted) << responses[0].status().message();
  EXPECT_THAT(responses[0].status().message(), HasSubstr("superseded"));
  EXPECT_EQ(responses[1].status().code(), aborted);
  EXPECT_EQ(responses[2].status().code(), 0) << responses[2].status().message();
  EXPECT_EQ(responses[2].response().timing().batch_size(), 1u);
  const std::string text = server().metrics().SerializeText();
  EXPECT_THAT(text, HasSubstr("dog_stream_stale_frames_dropped_total{model=\"seg\"} 2"));
  EXPECT_THAT(text, HasSubstr("dog_device_frames_total{device=\"cpu\",model=\"seg\"} 1"));
  EXPECT_THAT(text, HasSubstr("dog_rejected_requests_total{reason=\"superseded\"} 2"));
}

}  // namespace
}  // namespace dog::server::testing
