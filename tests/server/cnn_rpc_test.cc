// Segment / Orient with CNN fixture models on the cpu backend: labels refined with the grid's
// occupancy, the probability plane in every dtype, objects and their scores, CNN headings from
// the per-cell orientation, compare_with_baseline, ListModels / GetModelInfo, health and metrics.
#include <cmath>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "core/grid/derived.h"
#include "core/grid/plane_codec.h"
#include "core/objects/objects.h"
#include "gmock/gmock.h"
#include "grpcpp/create_channel.h"
#include "gtest/gtest.h"
#include "server/baseline_comparison.h"
#include "tests/server/grpc_probe.h"
#include "tests/server/model_repo.h"
#include "tests/server/server_fixture.h"
#include "tests/util/grid_builder.h"
#include "wire/grid_codec.h"
#include "wire/response_codec.h"

namespace dog::server::testing {
namespace {

using ::testing::HasSubstr;

std::vector<float> DecodeProbability(const v1::InferenceResponse& r) {
  std::vector<float> p(static_cast<std::size_t>(r.rows()) * r.cols());
  const absl::Status s = DecodePlane(wire::ViewOf(r.dynamic_probability()), "p", p);
  EXPECT_TRUE(s.ok()) << s;
  return p;
}

// One server for the whole suite (loading and warming up models takes a while on 2 cores).
struct SharedCnnServer {
  absl::Status start_status;  // why the suite's server did not start
  ModelRepo repo;
  std::unique_ptr<DogServer> server;
  std::optional<client::DogClient> client;
};

class CnnRpcTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    shared_ = std::make_unique<SharedCnnServer>();
    ModelSpec seg = Spec("seg"), orient = Spec("orient");
    seg.optional = orient.optional = true;
    ServerConfig config = CnnConfig(shared_->repo, {seg, orient});
    config.default_model = "seg";
    auto started = DogServer::Start(config, [](const std::string&) {});
    // Not asserted here: GoogleTest would report the suite's tests as skipped, not failed.
    if (!started.ok()) {
      shared_->start_status = started.status();
      return;
    }
    shared_->server = *std::move(started);
    client::ClientOptions options;
    options.deadline = std::chrono::milliseconds(20000);
    shared_->client.emplace(*client::DogClient::Connect(shared_->server->address(), options));
  }
  static void TearDownTestSuite() { shared_.reset(); }
  // Every test loads the models it uses (CTest runs each test in its own process; loading is the
  // slow part): seg = vgg_fcn32s (no heads), orient = alex_fcn4s_orient (version 3).
  void SetUp() override {
    ASSERT_TRUE(shared_->start_status.ok()) << "server start: " << shared_->start_status;
    ASSERT_NE(shared_->server, nullptr);
  }
  void Need(const std::vector<std::string>& names) {
    for (const std::string& name : names) {
      const bool is_seg = name == "seg";
      const std::string version = is_seg ? "1" : "3";
      if (shared_->server->registry().Find(name, version).ok()) continue;
      shared_->repo.Add(name, version, is_seg ? "vgg_fcn32s" : "alex_fcn4s_orient");
      const absl::StatusOr<v1::ModelStatus> s = shared_->server->models().Load(name, version);
      ASSERT_TRUE(s.ok()) << s.status();
    }
  }
  client::DogClient& client() { return *shared_->client; }
  DogServer& server() { return *shared_->server; }
  v1::InferenceRequest Request(uint64_t seed = 1) { return RequestFor(FixtureGrid(seed)); }

  static std::unique_ptr<SharedCnnServer> shared_;
};
std::unique_ptr<SharedCnnServer> CnnRpcTest::shared_;

TEST_F(CnnRpcTest, SegmentLabelsAreTheRefinedDecisionOfTheProbability) {
  Need({"seg"});
  v1::InferenceRequest request = Request();
  request.set_probability_dtype(v1::PLANE_DTYPE_FLOAT32);
  const absl::StatusOr<v1::InferenceResponse> r = client().Segment(request);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->model_name(), "seg");  // the first configured CNN is the default
  EXPECT_EQ(r->model_version(), "1");
  ASSERT_EQ(r->rows(), 60u);
  ASSERT_EQ(r->cols(), 90u);
  const std::vector<uint8_t> labels = *wire::LabelsFromResponse(*r);
  const std::vector<float> p = DecodeProbability(*r);
  const Grid grid = FixtureGrid(1);
  EXPECT_FLOAT_EQ(r->decision_threshold(), 0.5f);  // the model's threshold
  EXPECT_FLOAT_EQ(r->occupancy_threshold(), 0.7f);
  int occupied = 0;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const float betp =
        PignisticOccupancy(grid.plane(Channel::kOccMass)[i], grid.plane(Channel::kFreeMass)[i]);
    ASSERT_GE(p[i], 0.0f);
    ASSERT_LE(p[i], 1.0f);
    if (betp < 0.7f) {
      ASSERT_EQ(labels[i], 0) << "cell " << i << " is not occupied";
    } else {
      ++occupied;
      ASSERT_EQ(labels[i], p[i] >= 0.5f ? 2 : 1) << "cell " << i;
    }
  }
  EXPECT_GT(occupied, 100);
  EXPECT_GT(r->timing().infer_us(), 0.0);
  EXPECT_EQ(r->timing().batch_size(), 1u);
  for (const v1::DynamicObject& o : r->objects()) {
    EXPECT_GE(o.score(), 0.5f);  // mean P(dynamic) of dynamic cells
    EXPECT_LE(o.score(), 1.0f);
    EXPECT_FALSE(o.has_heading_cnn_rad());  // Segment has no CNN heading
  }
}

TEST_F(CnnRpcTest, ProbabilityPlaneDtypeFollowsTheRequest) {
  Need({"seg"});
  const std::pair<v1::PlaneDtype, std::size_t> cases[] = {{v1::PLANE_DTYPE_UNSPECIFIED, 1},
                                                          {v1::PLANE_DTYPE_UINT8, 1},
                                                          {v1::PLANE_DTYPE_FLOAT16, 2},
                                                          {v1::PLANE_DTYPE_FLOAT32, 4}};
  v1::InferenceRequest request = Request();
  request.set_probability_dtype(v1::PLANE_DTYPE_FLOAT32);
  request.set_decision_threshold(0.3f);  // the fixture model finds objects at this threshold
  const absl::StatusOr<v1::InferenceResponse> float32 = client().Segment(request);
  ASSERT_TRUE(float32.ok()) << float32.status();
  const std::vector<float> exact = DecodeProbability(*float32);
  ASSERT_GT(float32->objects_size(), 0);
  for (const auto& [dtype, bytes] : cases) {
    SCOPED_TRACE(dtype);
    request.set_probability_dtype(dtype);
    const absl::StatusOr<v1::InferenceResponse> r = client().Segment(request);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_EQ(r->dynamic_probability().data().size(), 60u * 90u * bytes);
    const std::vector<float> p = DecodeProbability(*r);
    for (std::size_t i = 0; i < p.size(); ++i) {
      ASSERT_NEAR(p[i], exact[i], bytes == 1 ? 0.5f / 255 + 1e-6f : 1e-3f);
    }
    if (bytes == 1) {
      // Quantised by the engine, bit for bit as the wire's encoder quantises the float plane.
      EXPECT_EQ(r->dynamic_probability().data(),
                EncodePlane(exact, PlaneDtype::kUint8, 1.0f / 255.0f, 0.0f));
    }
    // Scores are means of the plane as sent: within half a UINT8 step of the float ones.
    ASSERT_EQ(r->objects_size(), float32->objects_size());
    for (int k = 0; k < r->objects_size(); ++k) {
      EXPECT_NEAR(r->objects(k).score(), float32->objects(k).score(),
                  bytes == 1 ? 0.5f / 255 + 1e-6f : 1e-3f);
    }
  }
  request.set_omit_probability(true);
  EXPECT_FALSE(client().Segment(request)->has_dynamic_probability());
}

TEST_F(CnnRpcTest, DecisionThresholdOverridesTheModelsAndIsChecked) {
  Need({"seg"});
  v1::InferenceRequest request = Request();
  request.set_decision_threshold(0.0f);
  const absl::StatusOr<v1::InferenceResponse> all = client().Segment(request);
  ASSERT_TRUE(all.ok()) << all.status();
  EXPECT_FLOAT_EQ(all->decision_threshold(), 0.0f);
  // The StatusOr is kept: a range-for over `*LabelsFromResponse(...)` reads a destroyed temporary.
  const absl::StatusOr<std::vector<uint8_t>> labels = wire::LabelsFromResponse(*all);
  ASSERT_TRUE(labels.ok()) << labels.status();
  for (uint8_t l : *labels) ASSERT_NE(l, 1);  // occupied -> dynamic
  request.set_decision_threshold(1.5f);
  const absl::Status bad = client().Segment(request).status();
  EXPECT_EQ(bad.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(bad.message()), HasSubstr("decision_threshold"));
}

TEST_F(CnnRpcTest, OrientHeadingIsTheClusterMeanOfTheOrientationPlane) {
  Need({"seg", "orient"});
  v1::InferenceRequest request = Request(2);
  request.set_include_orientation_plane(true);
  const absl::StatusOr<v1::InferenceResponse> r = client().Orient(request);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->model_name(), "orient");  // the first model with heads
  ASSERT_EQ(r->orientation().data().size(), 60u * 90u * 4u);
  std::vector<float> angle(60 * 90);
  ASSERT_TRUE(DecodePlane(wire::ViewOf(r->orientation()), "o", angle).ok());
  const std::vector<uint8_t> labels = *wire::LabelsFromResponse(*r);
  const Grid grid = FixtureGrid(2);
  const std::vector<uint32_t> ids = *ClusterDynamicCells(grid.geometry(), labels, ClusterParams{});
  const std::vector<DynamicObject> objects = ExtractObjects(grid, ids);
  ASSERT_EQ(static_cast<int>(objects.size()), r->objects_size());
  ASSERT_GT(objects.size(), 0u) << "the fixture scene should yield objects";
  for (std::size_t k = 0; k < objects.size(); ++k) {
    double s = 0, c = 0;
    for (int cell : objects[k].cells) {
      s += std::sin(angle[cell]);
      c += std::cos(angle[cell]);
    }
    const v1::DynamicObject& o = r->objects(static_cast<int>(k));
    ASSERT_TRUE(o.has_heading_cnn_rad());
    EXPECT_NEAR(o.heading_cnn_rad(), std::atan2(s, c), 1e-4);
    EXPECT_NEAR(o.heading_velocity_rad(), objects[k].heading_velocity_rad, 1e-9);
    for (float a : angle) ASSERT_TRUE(a > -3.1416f && a <= 3.1416f);
  }
  request.set_include_orientation_plane(false);
  EXPECT_FALSE(client().Orient(request)->has_orientation());
}

TEST_F(CnnRpcTest, TaskAndGridMismatchesAreInvalidArgument) {
  Need({"seg", "orient"});
  v1::InferenceRequest request = Request();
  request.set_model_name("seg");
  const absl::Status orient = client().Orient(request).status();
  EXPECT_EQ(orient.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(orient.message()), HasSubstr("does not serve the orientation task"));
  const absl::Status size =
      client().Segment(RequestFor(dog::testing::MakeDemoGrid(64, 64, 1))).status();
  EXPECT_EQ(size.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(size.message()), HasSubstr("serves 60 x 90 grids, got 64 x 64"));
  request.set_model_name("seg");
  request.set_model_version("2");
  EXPECT_EQ(client().Segment(request).status().code(), absl::StatusCode::kNotFound);
  request.set_model_name("orient");
  request.set_model_version("3");
  EXPECT_TRUE(client().Segment(request).ok());  // an Orient model also segments
}

TEST_F(CnnRpcTest, CompareWithBaselineReportsTheAgreement) {
  Need({"seg"});
  v1::InferenceRequest request = Request(3);
  request.set_compare_with_baseline(true);
  const absl::StatusOr<v1::InferenceResponse> r = client().Segment(request);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_TRUE(r->has_comparison());
  const absl::StatusOr<v1::InferenceResponse> base = client().Baseline(Request(3));
  ASSERT_TRUE(base.ok());
  EXPECT_EQ(r->comparison().baseline_labels(), base->labels());
  EXPECT_FLOAT_EQ(r->mahalanobis_threshold(), 3.0f);
  // The numbers follow from the two label planes.
  const std::vector<uint8_t> cnn = *wire::LabelsFromResponse(*r);
  const std::vector<uint8_t> nuss = *wire::LabelsFromResponse(*base);
  const BaselineAgreement expect = CompareLabels(cnn, {}, nuss, {});
  EXPECT_DOUBLE_EQ(r->comparison().dynamic_f1(), expect.dynamic_f1);
  EXPECT_DOUBLE_EQ(r->comparison().disagreement_ratio(), expect.disagreement_ratio);
  EXPECT_LE(r->comparison().objects_only_cnn_size(), r->objects_size());
  EXPECT_LE(r->comparison().objects_only_baseline(), static_cast<uint32_t>(base->objects_size()));
  EXPECT_THAT(server().metrics().SerializeText(),
              HasSubstr("dog_cnn_baseline_disagreement_ratio_count{model=\"seg\"}"));
  EXPECT_FALSE(client().Segment(Request(3))->has_comparison());
}

TEST_F(CnnRpcTest, ListModelsAndGetModelInfoDescribeTheCnns) {
  Need({"seg", "orient"});
  const absl::StatusOr<v1::ListModelsResponse> list = client().ListModels();
  ASSERT_TRUE(list.ok()) << list.status();
  EXPECT_EQ(list->default_model(), "seg");
  ASSERT_EQ(list->models_size(), 3);  // baseline, seg, orient
  const absl::StatusOr<v1::ModelInfo> info = client().GetModelInfo("orient");
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->version(), "3");
  EXPECT_EQ(info->architecture(), "alex_fcn4s");
  EXPECT_THAT(info->tasks(), ::testing::ElementsAre(v1::TASK_SEGMENT, v1::TASK_ORIENT));
  EXPECT_EQ(info->input_encoding(), 5u);  // the fixture's dog.input_encoding
  EXPECT_FLOAT_EQ(info->input_range(), 10.0f);
  EXPECT_TRUE(info->discretized_8bit());
  EXPECT_EQ(info->rows(), 60u);
  EXPECT_EQ(info->cols(), 90u);
  EXPECT_EQ(info->stride(), 32u);
  EXPECT_THAT(info->classes(), ::testing::ElementsAre("static", "dynamic"));
  EXPECT_TRUE(info->orientation_heads());
  EXPECT_FLOAT_EQ(info->decision_threshold(), 0.5f);
  EXPECT_EQ(info->backend(), "cpu");
  EXPECT_EQ(info->precision(), "fp32");
  EXPECT_TRUE(info->ready());
  EXPECT_EQ(info->parameters().at("max_batch"), "4");
  EXPECT_EQ(info->parameters().at("orientation_heads"), "tanh");
  EXPECT_THAT(info->devices(), ::testing::ElementsAre("cpu"));
  EXPECT_FALSE(client().GetModelInfo("seg")->orientation_heads());
}

TEST_F(CnnRpcTest, HealthNamesAndModelMetricsFollowTheLoadedModels) {
  Need({"seg", "orient"});
  const auto channel = grpc::CreateChannel(server().address(), grpc::InsecureChannelCredentials());
  for (const char* name : {"", "dog.v1.DogInference", "dog.v1.DogAdmin", "seg", "orient",
                           "nuss_baseline", "seg@cpu", "orient@cpu"}) {
    EXPECT_EQ(*HealthCheck(channel, name), 1) << name;
  }
  // Never placed there: an unknown service name.
  EXPECT_EQ(HealthCheck(channel, "seg@cuda:0").status().code(), absl::StatusCode::kNotFound);
  const std::string text = server().metrics().SerializeText();
  EXPECT_THAT(text, HasSubstr("dog_model_loaded{backend=\"cpu\",model=\"seg\",precision=\"fp32\","
                              "version=\"1\"} 1"));
  EXPECT_THAT(text,
              HasSubstr("dog_model_memory_bytes{device=\"cpu\",model=\"orient\",version=\"3\"}"));
  EXPECT_THAT(text, HasSubstr("dog_model_loads_total{model=\"seg\",result=\"ok\"} 1"));
  EXPECT_THAT(text, HasSubstr("dog_device_inflight_frames{device=\"cpu\",model=\"seg\"} 0"));
}

}  // namespace
}  // namespace dog::server::testing
