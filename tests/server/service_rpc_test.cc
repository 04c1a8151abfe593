// ListModels / GetModelInfo, Segment / Orient without a CNN, health, reflection and metrics; the
// shutdown grace (NOT_SERVING while new calls are still served).
#include <chrono>
#include <string>
#include <thread>

#include "absl/strings/match.h"
#include "gmock/gmock.h"
#include "grpcpp/create_channel.h"
#include "grpcpp/security/credentials.h"
#include "gtest/gtest.h"
#include "tests/server/grpc_probe.h"
#include "tests/server/server_fixture.h"
#include "tests/util/grid_builder.h"

namespace dog::server::testing {
namespace {

using ::testing::HasSubstr;

class ServiceRpcTest : public ServerTest {
 protected:
  void SetUp() override { StartServer(); }
  std::shared_ptr<grpc::Channel> RawChannel() {
    return grpc::CreateChannel(server().address(), grpc::InsecureChannelCredentials());
  }
};

TEST_F(ServiceRpcTest, ListModelsDescribesTheBaseline) {
  const absl::StatusOr<v1::ListModelsResponse> list = client().ListModels();
  ASSERT_TRUE(list.ok()) << list.status();
  EXPECT_EQ(list->default_model(), "nuss_baseline");
  ASSERT_EQ(list->models_size(), 1);
  const v1::ModelInfo& info = list->models(0);
  EXPECT_EQ(info.name(), "nuss_baseline");
  EXPECT_EQ(info.version(), "1");
  EXPECT_EQ(info.architecture(), "nuss_baseline");
  EXPECT_EQ(info.backend(), "native");
  EXPECT_TRUE(info.ready());
  ASSERT_EQ(info.tasks_size(), 1);
  EXPECT_EQ(info.tasks(0), v1::TASK_BASELINE);
  EXPECT_THAT(info.classes(), ::testing::ElementsAre("free_or_unknown", "static", "dynamic"));
  EXPECT_EQ(info.parameters().at("occupancy_threshold"), "0.7");
  EXPECT_EQ(info.parameters().at("mahalanobis_threshold"), "3");
  EXPECT_EQ(info.parameters().at("cluster_eps_cells"), "2");
  EXPECT_EQ(info.parameters().at("cluster_min_pts"), "3");
}

TEST_F(ServiceRpcTest, ConfiguredDefaultsShowInModelInfoAndApply) {
  TearDown();
  ServerConfig config = TestConfig();
  config.baseline.mahalanobis_threshold = 5.5f;
  config.clustering.min_pts = 4;
  StartServer(config);
  const absl::StatusOr<v1::ModelInfo> info = client().GetModelInfo("nuss_baseline");
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->parameters().at("mahalanobis_threshold"), "5.5");
  EXPECT_EQ(info->parameters().at("cluster_min_pts"), "4");
  const absl::StatusOr<v1::InferenceResponse> r =
      client().Baseline(RequestFor(dog::testing::MakeDemoGrid(32, 32, 1)));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FLOAT_EQ(r->mahalanobis_threshold(), 5.5f);
}

TEST_F(ServiceRpcTest, GetModelInfoFindsTheBaselineAndRejectsUnknownNames) {
  const absl::StatusOr<v1::ModelInfo> info = client().GetModelInfo("nuss_baseline", "1");
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->name(), "nuss_baseline");

  const absl::StatusOr<v1::ModelInfo> unknown = client().GetModelInfo("vgg_fcn32s");
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(unknown.status().message()), HasSubstr("\"vgg_fcn32s\""));
  EXPECT_THAT(std::string(unknown.status().message()), HasSubstr("\"nuss_baseline\""));

  const absl::StatusOr<v1::ModelInfo> version = client().GetModelInfo("nuss_baseline", "7");
  EXPECT_EQ(version.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(version.status().message()), HasSubstr("version \"7\""));
}

TEST_F(ServiceRpcTest, SegmentAndOrientAreUnavailableWithoutACnnModel) {
  const v1::InferenceRequest request = RequestFor(dog::testing::MakeDemoGrid(16, 16, 1));
  const absl::StatusOr<v1::InferenceResponse> seg = client().Segment(request);
  EXPECT_EQ(seg.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(seg.status().message(),
            "no segmentation model is loaded (requested \"default\"); this server serves only "
            "\"nuss_baseline\"");
  v1::InferenceRequest named = request;
  named.set_model_name("alex_fcn4s");
  const absl::StatusOr<v1::InferenceResponse> orient = client().Orient(named);
  EXPECT_EQ(orient.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(orient.status().message(),
            "no orientation model is loaded (requested \"alex_fcn4s\"); this server serves only "
            "\"nuss_baseline\"");
}

TEST_F(ServiceRpcTest, HealthIsServingPerServiceName) {
  auto channel = RawChannel();
  for (const char* name : {"", "dog.v1.DogInference", "nuss_baseline"}) {
    const absl::StatusOr<int> status = HealthCheck(channel, name);
    ASSERT_TRUE(status.ok()) << name << ": " << status.status();
    EXPECT_EQ(*status, 1) << "service \"" << name << "\" should be SERVING";
  }
  const absl::StatusOr<int> unknown = HealthCheck(channel, "no.such.Service");
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kNotFound);
}

class ShutdownGraceTest : public ServerTest {
 protected:
  static constexpr double kGraceS = 2.0;
  void SetUp() override {
    ServerConfig config = TestConfig();
    config.shutdown_grace_s = kGraceS;
    StartServer(config);
  }
};

TEST_F(ShutdownGraceTest, NewCallsAreServedWhileNotServingDuringTheGrace) {
  auto channel = grpc::CreateChannel(server().address(), grpc::InsecureChannelCredentials());
  const auto start = std::chrono::steady_clock::now();
  std::thread stopper([this] { server().Shutdown(); });
  bool not_serving = false;
  for (int i = 0; i < 300 && !not_serving; ++i) {
    const absl::StatusOr<int> status = HealthCheck(channel, "");
    not_serving = status.ok() && *status == 2;
    if (!not_serving) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_TRUE(not_serving) << "health never went NOT_SERVING after Shutdown()";
  // A client that does not watch health (pick_first) is still answered, not CANCELLED ...
  client::ClientOptions plain;
  plain.lb_policy = "";
  absl::StatusOr<client::DogClient> unwatched =
      client::DogClient::Connect(server().address(), plain);
  ASSERT_TRUE(unwatched.ok()) << unwatched.status();
  const v1::InferenceRequest request = RequestFor(dog::testing::MakeDemoGrid(32, 32, 1));
  const absl::StatusOr<v1::InferenceResponse> r = unwatched->Baseline(request);
  EXPECT_TRUE(r.ok()) << r.status();
  // ... while the health-watching default client moves off this server (none is left) as soon
  // as its health watch delivers NOT_SERVING.
  absl::Status moved;
  for (int i = 0; i < 100 && !absl::IsUnavailable(moved); ++i) {
    moved = client().Baseline(request).status();
    if (!absl::IsUnavailable(moved)) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_TRUE(absl::IsUnavailable(moved)) << moved;
  EXPECT_THAT(std::string(moved.message()), HasSubstr("unhealthy"));
  stopper.join();
  EXPECT_GE(std::chrono::steady_clock::now() - start,
            std::chrono::duration<double>(kGraceS * 0.95));
}

TEST_F(ServiceRpcTest, ReflectionListsTheServices) {
  const absl::StatusOr<std::string> reply = ReflectionListServices(RawChannel());
  ASSERT_TRUE(reply.ok()) << reply.status();
  EXPECT_THAT(*reply, HasSubstr("dog.v1.DogInference"));
  EXPECT_THAT(*reply, HasSubstr("grpc.health.v1.Health"));
}

TEST_F(ServiceRpcTest, MetricsHaveTheDocumentedFamiliesAfterCalls) {
  const v1::InferenceRequest good = RequestFor(dog::testing::MakeDemoGrid(64, 64, 2));
  ASSERT_TRUE(client().Baseline(good).ok());
  v1::InferenceRequest bad = good;
  bad.mutable_grid()->clear_vel_x();
  ASSERT_FALSE(client().Baseline(bad).ok());
  ASSERT_FALSE(client().Segment(good).ok());
  ASSERT_TRUE(client().ListModels().ok());

  const std::string text = server().metrics().SerializeText();
  for (const char* needle :
       {"# TYPE dog_requests_total counter",
        "dog_requests_total{code=\"OK\",model=\"nuss_baseline\",rpc=\"Baseline\"} 1",
        "dog_requests_total{code=\"INVALID_ARGUMENT\",model=\"nuss_baseline\",rpc=\"Baseline\"} 1",
        "dog_requests_total{code=\"UNAVAILABLE\",model=\"unknown\",rpc=\"Segment\"} 1",
        "# TYPE dog_request_duration_seconds histogram",
        "dog_request_duration_seconds_count{model=\"nuss_baseline\",rpc=\"Baseline\",stage="
        "\"infer\"} 1",
        "stage=\"decode\"",
        "stage=\"queue\"",
        "stage=\"preprocess\"",
        "stage=\"postprocess\"",
        "stage=\"encode\"",
        "stage=\"total\"",
        "# TYPE dog_inflight_requests gauge",
        "dog_inflight_requests 0",
        "# TYPE dog_stream_active gauge",
        "# TYPE dog_queue_depth gauge",
        "# TYPE dog_objects_per_frame histogram",
        "# TYPE dog_dynamic_cell_ratio histogram",
        "dog_rejected_requests_total{reason=\"invalid_grid\"} 1",
        "dog_rejected_requests_total{reason=\"model_unavailable\"} 1"}) {
    EXPECT_THAT(text, HasSubstr(needle));
  }
}

TEST_F(ServiceRpcTest, MetricsEndpointServesTheRegistryOverHttp) {
  TearDown();
  ServerConfig config = TestConfig();
  config.metrics_listen = "127.0.0.1:0";
  StartServer(config);
  ASSERT_NE(server().metrics_port(), 0);
  ASSERT_TRUE(client().Baseline(RequestFor(dog::testing::MakeDemoGrid(32, 32, 4))).ok());
  const absl::StatusOr<std::string> body = HttpGet(server().metrics_port(), "/metrics");
  ASSERT_TRUE(body.ok()) << body.status();
  EXPECT_THAT(*body, HasSubstr("dog_requests_total{code=\"OK\",model=\"nuss_baseline\""));
  EXPECT_THAT(*body, HasSubstr("dog_request_duration_seconds_bucket"));
}

}  // namespace
}  // namespace dog::server::testing
