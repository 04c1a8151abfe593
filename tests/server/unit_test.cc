// Unit tests of the server's small parts: status mapping, worker pool, registry resolution.
#include <atomic>
#include <chrono>
#include <fstream>
#include <future>
#include <iterator>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "server/baseline_servable.h"
#include "server/cnn_servable.h"
#include "server/dog_server.h"
#include "server/inference_handler.h"
#include "server/metrics.h"
#include "server/model_registry.h"
#include "server/registry_setup.h"
#include "server/status_map.h"
#include "server/worker_pool.h"

namespace dog::server {
namespace {

using ::testing::HasSubstr;

// The object score is the mean of the plane the answer carries: float values, or UINT8 steps.
TEST(CnnObjectScoreTest, MeanOverTheObjectsCellsOfEitherPlane) {
  DynamicObject object;
  object.cells = {0, 2, 3};
  const std::vector<float> p = {0.5f, 0.9f, 0.25f, 0.75f};
  EXPECT_FLOAT_EQ(CnnObjectScore(object, std::span<const float>(p)), 0.5f);
  const std::vector<uint8_t> q = {255, 0, 51, 0};
  EXPECT_FLOAT_EQ(CnnObjectScore(object, std::span<const uint8_t>(q)), 306.0f / 255.0f / 3.0f);
  EXPECT_EQ(CnnObjectScore(DynamicObject{}, std::span<const uint8_t>(q)), 0.0f);
}

TEST(ListenAddressTest, BoundPortReplacesTheRequestedOneExceptOnUnixSockets) {
  EXPECT_EQ(WithPort("0.0.0.0:0", 50051), "0.0.0.0:50051");
  EXPECT_EQ(WithPort("[::]:0", 7), "[::]:7");
  EXPECT_EQ(WithPort("unix:/run/dogserve/grpc.sock", 1), "unix:/run/dogserve/grpc.sock");
  EXPECT_TRUE(IsUnixSocketAddress("unix-abstract:dogserve"));
  EXPECT_FALSE(IsUnixSocketAddress("localhost:50051"));
}

TEST(StatusMapTest, CanonicalCodesKeepTheirNumberAndMessage) {
  for (int code = 0; code <= 16; ++code) {
    const absl::Status s(static_cast<absl::StatusCode>(code), code == 0 ? "" : "grid.rows: bad");
    const grpc::Status g = ToGrpcStatus(s);
    EXPECT_EQ(static_cast<int>(g.error_code()), code);
    if (code != 0) {
      EXPECT_EQ(g.error_message(), "grid.rows: bad");
    }
  }
  EXPECT_EQ(ToGrpcCode(static_cast<absl::StatusCode>(42)), grpc::StatusCode::INTERNAL);
  v1::FrameStatus frame;
  ToFrameStatus(absl::NotFoundError("model \"x\""), &frame);
  EXPECT_EQ(frame.code(), 5);
  EXPECT_EQ(frame.message(), "model \"x\"");
}

TEST(WorkerPoolTest, RunsInOrderRejectsBeyondCapacityAndDrainsOnShutdown) {
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  std::vector<int> order;
  std::mutex mu;
  std::atomic<int> started{0};
  WorkerPool pool(1, 2);
  ASSERT_TRUE(pool.TrySubmit([&] {
    started = 1;
    gate.wait();
  }));
  while (started == 0) std::this_thread::yield();
  ASSERT_TRUE(pool.TrySubmit([&] {
    std::lock_guard l(mu);
    order.push_back(1);
  }));
  ASSERT_TRUE(pool.TrySubmit([&] {
    std::lock_guard l(mu);
    order.push_back(2);
  }));
  EXPECT_EQ(pool.depth(), 2u);
  EXPECT_FALSE(pool.TrySubmit([&] {
    std::lock_guard l(mu);
    order.push_back(3);
  }));
  release.set_value();
  pool.Shutdown();
  EXPECT_EQ(order, (std::vector<int>{1, 2}));
  EXPECT_FALSE(pool.TrySubmit([] {}));
}

TEST(WorkerPoolTest, DepthObserverSeesChanges) {
  std::vector<std::size_t> seen;
  std::mutex mu;
  {
    WorkerPool pool(1, 8, [&](std::size_t d) { seen.push_back(d); });
    for (int i = 0; i < 3; ++i) ASSERT_TRUE(pool.TrySubmit([] {}));
  }
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.back(), 0u);
}

TEST(ModelRegistryTest, ResolvesTasksAndVersions) {
  ModelRegistry registry;
  auto v1_servable = BaselineServable::Create({}, {});
  ASSERT_TRUE(v1_servable.ok());
  ASSERT_TRUE(registry.Register(std::move(*v1_servable)).ok());
  auto duplicate = BaselineServable::Create({}, {});
  EXPECT_EQ(registry.Register(std::move(*duplicate)).code(), absl::StatusCode::kAlreadyExists);

  auto baseline = registry.Resolve(v1::TASK_BASELINE, "ignored", "");
  ASSERT_TRUE(baseline.ok());
  EXPECT_EQ((*baseline)->info().name(), "nuss_baseline");
  auto segment = registry.Resolve(v1::TASK_SEGMENT, "", "");
  EXPECT_EQ(segment.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(std::string(segment.status().message()), HasSubstr("requested \"default\""));
  EXPECT_EQ(registry.Find("nuss_baseline", "2").status().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(registry.Find("nuss_baseline", "1").ok());
  EXPECT_EQ(registry.List().models_size(), 1);
}

TEST(ModelRegistryTest, NumericVersionsCompareAsNumbers) {
  EXPECT_TRUE(VersionNewer("10", "9"));
  EXPECT_FALSE(VersionNewer("9", "10"));
  EXPECT_TRUE(VersionNewer("b", "a"));
}

// The fuzz target's valid seeds must reach the full success path (else the fuzzer would only
// explore error paths); its malformed seeds must be rejected.
TEST(InferenceHandlerTest, FuzzSeedCorpusReachesSuccessAndErrorPaths) {
  auto registry = BuildModelRegistry(ServerConfig{});
  ASSERT_TRUE(registry.ok());
  ServerMetrics metrics;
  const InferenceHandler handler(**registry, metrics);
  const std::string dir = "tests/fuzz/server_request/corpus/";
  for (const auto& [name, expect_ok] :
       std::vector<std::pair<std::string, bool>>{{"baseline_f32_6x8", true},
                                                 {"baseline_f16_6x8", true},
                                                 {"baseline_u8_6x8", true},
                                                 {"thresholds_and_clustering", true},
                                                 {"missing_plane", false},
                                                 {"threshold_nan", false},
                                                 {"huge_header_tiny_planes", false},
                                                 {"unknown_dtype", false}}) {
    std::ifstream in(dir + name, std::ios::binary);
    ASSERT_TRUE(in) << name;
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    v1::InferenceRequest request;
    ASSERT_TRUE(request.ParseFromString(bytes)) << name;
    v1::InferenceResponse response;
    const auto now = std::chrono::steady_clock::now();
    const FrameOutcome outcome =
        handler.Handle(v1::TASK_BASELINE, "Baseline", request, now, now, &response);
    EXPECT_EQ(outcome.status.ok(), expect_ok) << name << ": " << outcome.status;
    if (name == "baseline_f32_6x8") {
      EXPECT_EQ(response.objects_size(), 1);  // the seed's 3 x 4 moving box
    }
  }
}

}  // namespace
}  // namespace dog::server
