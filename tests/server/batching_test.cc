// The per-model dynamic batcher seen through the RPCs: concurrent frames batch up to max_batch
// and each gets its own answer, bit-identical to the unbatched one; frames with other options
// batch separately; a deadline that passes in the model queue and a cancelled call are dropped
// before device work (dog_device_frames_total proves it); a full model queue is UNAVAILABLE with
// a retry hint; several sessions of one model serve concurrently.
#include <atomic>
#include <chrono>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "grpcpp/client_context.h"
#include "gtest/gtest.h"
#include "tests/server/model_repo.h"
#include "tests/server/server_fixture.h"

namespace dog::server::testing {
namespace {

using ::testing::HasSubstr;

constexpr char kOrientFixture[] = "alex_fcn4s_orient";

struct SharedBatchServer {
  absl::Status start_status;  // why the suite's server did not start
  ModelRepo repo;
  std::unique_ptr<DogServer> server;
  std::optional<client::DogClient> client;
};

// One server per test process; each test loads only the models it uses (CTest runs every test in
// a process of its own, and loading is the slow part on 2 cores). The config lists every model as
// optional, so the folders are added, then loaded through the model manager with its settings.
class BatchingTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    shared_ = std::make_unique<SharedBatchServer>();
    std::vector<ModelSpec> specs = {
        Spec("single", /*max_batch=*/1),     Spec("batched", 4, 1'000'000),
        Spec("mixed", 4, 300'000),           Spec("slowfill", 4, 1'000'000),
        Spec("tinyqueue", 2, 500'000, 1, 1), Spec("twosessions", 1, 0, /*sessions=*/2)};
    ModelSpec idle = Spec("idle", 4, 1'000'000);
    idle.wait_when_idle = false;
    specs.push_back(idle);
    for (ModelSpec& spec : specs) spec.optional = true;
    auto started = DogServer::Start(CnnConfig(shared_->repo, specs), [](const std::string&) {});
    // Not asserted here: GoogleTest would report the suite's tests as skipped, not failed.
    if (!started.ok()) {
      shared_->start_status = started.status();
      return;
    }
    shared_->server = *std::move(started);
    client::ClientOptions options;
    options.deadline = std::chrono::milliseconds(30000);
    shared_->client.emplace(*client::DogClient::Connect(shared_->server->address(), options));
  }
  static void TearDownTestSuite() { shared_.reset(); }
  void SetUp() override {
    ASSERT_TRUE(shared_->start_status.ok()) << "server start: " << shared_->start_status;
    ASSERT_NE(shared_->server, nullptr);
  }

  // Loads `names` (the orientation fixture) unless loaded.
  void Need(const std::vector<std::string>& names) {
    for (const std::string& name : names) {
      if (shared_->server->registry().Find(name, "1").ok()) continue;
      shared_->repo.Add(name, "1", kOrientFixture);
      const absl::StatusOr<v1::ModelStatus> s = shared_->server->models().Load(name, "1");
      ASSERT_TRUE(s.ok()) << s.status();
    }
  }
  client::DogClient& client() { return *shared_->client; }
  std::string Metrics() { return shared_->server->metrics().SerializeText(); }
  static v1::InferenceRequest Request(const std::string& model, uint64_t seed) {
    v1::InferenceRequest request = RequestFor(FixtureGrid(seed));
    request.set_model_name(model);
    request.set_probability_dtype(v1::PLANE_DTYPE_FLOAT32);
    request.set_include_orientation_plane(true);
    return request;
  }
  // Polls the metrics until `needle` appears (the server counts after it answers).
  bool WaitForMetric(const std::string& needle) {
    for (int i = 0; i < 400; ++i) {
      if (absl::StrContains(Metrics(), needle)) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }

  static std::unique_ptr<SharedBatchServer> shared_;
};
std::unique_ptr<SharedBatchServer> BatchingTest::shared_;

TEST_F(BatchingTest, ConcurrentFramesBatchAndMatchUnbatchedBitForBit) {
  Need({"single", "batched"});
  constexpr int kFrames = 4;
  // Two Segment and two Orient frames: the tasks share batches (same frame options).
  auto task = [](int i) { return i % 2 == 0 ? v1::TASK_SEGMENT : v1::TASK_ORIENT; };
  std::vector<v1::InferenceResponse> alone(kFrames);
  for (int i = 0; i < kFrames; ++i) {
    absl::StatusOr<v1::InferenceResponse> r = client().Run(task(i), Request("single", 10 + i));
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_EQ(r->timing().batch_size(), 1u);
    alone[i] = *std::move(r);
  }
  std::vector<absl::StatusOr<v1::InferenceResponse>> batched(kFrames, absl::UnknownError(""));
  std::vector<std::thread> threads;
  for (int i = 0; i < kFrames; ++i) {
    threads.emplace_back(
        [&, i] { batched[i] = client().Run(task(i), Request("batched", 10 + i)); });
  }
  for (auto& t : threads) t.join();
  for (int i = 0; i < kFrames; ++i) {
    ASSERT_TRUE(batched[i].ok()) << batched[i].status();
    const v1::InferenceResponse& b = *batched[i];
    EXPECT_EQ(b.timing().batch_size(), 4u) << "frame " << i;
    EXPECT_EQ(b.frame_index(), alone[i].frame_index());
    EXPECT_EQ(b.labels(), alone[i].labels()) << "frame " << i;
    EXPECT_EQ(b.dynamic_probability().data(), alone[i].dynamic_probability().data())
        << "frame " << i;
    EXPECT_EQ(b.orientation().data(), alone[i].orientation().data()) << "frame " << i;
    ASSERT_EQ(b.objects_size(), alone[i].objects_size());
    for (int k = 0; k < b.objects_size(); ++k) {
      EXPECT_EQ(b.objects(k).SerializeAsString(), alone[i].objects(k).SerializeAsString());
    }
  }
  const std::string text = Metrics();
  EXPECT_THAT(text, HasSubstr("dog_batch_size_count{model=\"batched\"} 1"));
  EXPECT_THAT(text, HasSubstr("dog_batch_size_sum{model=\"batched\"} 4"));
  EXPECT_THAT(text, HasSubstr("dog_device_frames_total{device=\"cpu\",model=\"batched\"} 4"));
  EXPECT_THAT(text, HasSubstr("dog_device_frames_total{device=\"cpu\",model=\"single\"} 4"));
}

TEST_F(BatchingTest, ALoneFrameOfAnIdleModelDoesNotWaitOutTheQueueDelay) {
  Need({"idle", "batched"});
  // max-queue-delay-us 1 s, wait-when-idle false: nothing else is coming, so the frame runs.
  for (uint64_t seed : {5, 6}) {
    const absl::StatusOr<v1::InferenceResponse> r = client().Segment(Request("idle", seed));
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_EQ(r->timing().batch_size(), 1u);
    EXPECT_LT(r->timing().queue_us(), 500'000) << "the frame waited out the queue delay";
  }
  EXPECT_EQ(client().GetModelInfo("idle")->parameters().at("wait_when_idle"), "false");
  EXPECT_EQ(client().GetModelInfo("batched")->parameters().at("wait_when_idle"), "true");
}

TEST_F(BatchingTest, FramesWithOtherOptionsRunInTheirOwnBatch) {
  Need({"mixed"});
  std::vector<absl::StatusOr<v1::InferenceResponse>> r(2, absl::UnknownError(""));
  std::thread a([&] { r[0] = client().Segment(Request("mixed", 1)); });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::thread b([&] {
    v1::InferenceRequest other = Request("mixed", 2);
    other.set_decision_threshold(0.25f);
    r[1] = client().Segment(other);
  });
  a.join();
  b.join();
  ASSERT_TRUE(r[0].ok()) << r[0].status();
  ASSERT_TRUE(r[1].ok()) << r[1].status();
  EXPECT_EQ(r[0]->timing().batch_size(), 1u);
  EXPECT_EQ(r[1]->timing().batch_size(), 1u);
  EXPECT_FLOAT_EQ(r[1]->decision_threshold(), 0.25f);
  EXPECT_THAT(Metrics(), HasSubstr("dog_batch_size_count{model=\"mixed\"} 2"));
}

TEST_F(BatchingTest, DeadlinePassedInTheModelQueueDoesNoDeviceWork) {
  Need({"slowfill"});
  client::ClientOptions options;
  options.deadline = std::chrono::milliseconds(150);
  absl::StatusOr<client::DogClient> hasty =
      client::DogClient::Connect(shared_->server->address(), options);
  ASSERT_TRUE(hasty.ok());
  // slowfill waits up to 1 s for a batch of 4; the only frame expires meanwhile.
  const absl::Status s = hasty->Segment(Request("slowfill", 1)).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kDeadlineExceeded) << s;
  ASSERT_TRUE(WaitForMetric("dog_expired_requests_total{model=\"slowfill\",queue=\"model\"} 1"))
      << Metrics();
  // The server answers the expired frame a moment after counting it (the client's own deadline
  // may have fired first): wait for the answer's count.
  EXPECT_TRUE(
      WaitForMetric("dog_requests_total{code=\"DEADLINE_EXCEEDED\","
                    "model=\"slowfill\",rpc=\"Segment\"} 1"))
      << Metrics();
  EXPECT_THAT(Metrics(), HasSubstr("dog_device_frames_total{device=\"cpu\",model=\"slowfill\"} 0"));
}

TEST_F(BatchingTest, CancelledCallDoesNoDeviceWork) {
  Need({"slowfill"});
  grpc::ClientContext context;
  v1::InferenceResponse response;
  std::thread canceller([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    context.TryCancel();
  });
  const v1::InferenceRequest request = Request("slowfill", 2);
  const grpc::Status s = client().stub().Segment(&context, request, &response);
  canceller.join();
  EXPECT_EQ(s.error_code(), grpc::StatusCode::CANCELLED);
  ASSERT_TRUE(
      WaitForMetric("dog_requests_total{code=\"CANCELLED\",model=\"slowfill\",rpc=\"Segment\"} 1"))
      << Metrics();
  EXPECT_THAT(Metrics(), HasSubstr("dog_device_frames_total{device=\"cpu\",model=\"slowfill\"} 0"));
}

TEST_F(BatchingTest, FullModelQueueIsUnavailableWithRetryHint) {
  Need({"tinyqueue"});
  // tinyqueue holds one frame (waiting up to 0.5 s for a second); the next is refused.
  absl::StatusOr<v1::InferenceResponse> first = absl::UnknownError("");
  std::thread a([&] { first = client().Segment(Request("tinyqueue", 3)); });
  ASSERT_TRUE(WaitForMetric("dog_model_queue_depth{model=\"tinyqueue\"} 1"));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  v1::InferenceResponse response;
  v1::InferenceRequest other = Request("tinyqueue", 4);
  other.set_decision_threshold(0.3f);  // cannot join the waiting frame's batch
  const grpc::Status s = client().stub().Segment(&context, other, &response);
  a.join();
  EXPECT_TRUE(first.ok()) << first.status();
  EXPECT_EQ(s.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_THAT(s.error_message(), HasSubstr("model queue is full"));
  const auto& trailers = context.GetServerTrailingMetadata();
  ASSERT_EQ(trailers.count("grpc-retry-pushback-ms"), 1u);
  EXPECT_THAT(Metrics(), HasSubstr("dog_rejected_requests_total{reason=\"queue_full\"}"));
}

TEST_F(BatchingTest, SeveralSessionsServeOneModelConcurrently) {
  Need({"single", "twosessions"});
  constexpr int kCalls = 8;
  const absl::StatusOr<v1::InferenceResponse> expect = client().Orient(Request("single", 7));
  ASSERT_TRUE(expect.ok());
  std::vector<absl::StatusOr<v1::InferenceResponse>> r(kCalls, absl::UnknownError(""));
  std::vector<std::thread> threads;
  for (int i = 0; i < kCalls; ++i) {
    threads.emplace_back([&, i] { r[i] = client().Orient(Request("twosessions", 7)); });
  }
  for (auto& t : threads) t.join();
  for (int i = 0; i < kCalls; ++i) {
    ASSERT_TRUE(r[i].ok()) << r[i].status();
    EXPECT_EQ(r[i]->labels(), expect->labels());
    EXPECT_EQ(r[i]->dynamic_probability().data(), expect->dynamic_probability().data());
  }
  EXPECT_EQ(client().GetModelInfo("twosessions")->parameters().at("sessions"), "2");
  EXPECT_THAT(Metrics(),
              HasSubstr(absl::StrCat(
                  "dog_device_frames_total{device=\"cpu\",model=\"twosessions\"} ", kCalls)));
}

}  // namespace
}  // namespace dog::server::testing
