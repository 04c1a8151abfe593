// Baseline RPC end to end through the client: results equal the core library bit for bit.
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/baseline/nuss_baseline.h"
#include "core/objects/objects.h"
#include "gtest/gtest.h"
#include "server/baseline_servable.h"
#include "tests/server/server_fixture.h"
#include "tests/util/grid_builder.h"
#include "wire/grid_codec.h"
#include "wire/response_codec.h"

namespace dog::server::testing {
namespace {

std::vector<uint8_t> CoreLabels(const Grid& grid, const BaselineParams& params) {
  std::vector<uint8_t> labels(grid.cell_count());
  EXPECT_TRUE(ClassifyBaseline(grid, params, labels).ok());
  return labels;
}

class BaselineRpcTest : public ServerTest {
 protected:
  void SetUp() override { StartServer(); }
};

TEST_F(BaselineRpcTest, LabelsEqualCoreBitForBit) {
  const Grid grid = dog::testing::MakeDemoGrid(120, 160, 7);
  const absl::StatusOr<v1::InferenceResponse> r = client().Baseline(RequestFor(grid));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->task(), v1::TASK_BASELINE);
  EXPECT_EQ(r->model_name(), "nuss_baseline");
  EXPECT_EQ(r->model_version(), "1");
  EXPECT_EQ(r->rows(), 120u);
  EXPECT_EQ(r->cols(), 160u);
  EXPECT_EQ(r->frame_index(), grid.frame_index);
  EXPECT_EQ(r->timestamp_us(), grid.timestamp_us);
  EXPECT_FLOAT_EQ(r->occupancy_threshold(), 0.7f);
  EXPECT_FLOAT_EQ(r->mahalanobis_threshold(), 3.0f);
  EXPECT_FALSE(r->has_dynamic_probability());  // Baseline has no probability plane
  const std::vector<uint8_t> expected = CoreLabels(grid, BaselineParams{});
  ASSERT_EQ(r->labels().size(), expected.size());
  EXPECT_EQ(r->labels(), wire::LabelsToBytes(expected));
  // The demo scene has moving vehicles: the comparison is not vacuous.
  EXPECT_GT(std::count(expected.begin(), expected.end(), uint8_t{2}), 0);
}

TEST_F(BaselineRpcTest, LossyTransportsEqualCoreOnTheDecodedGrid) {
  const Grid grid = dog::testing::MakeDemoGrid(64, 64, 3);
  for (PlaneDtype dtype : {PlaneDtype::kFloat16, PlaneDtype::kUint8}) {
    const v1::InferenceRequest request = RequestFor(grid, dtype);
    const absl::StatusOr<Grid> decoded = wire::GridFromProto(request.grid());
    ASSERT_TRUE(decoded.ok()) << decoded.status();
    const absl::StatusOr<v1::InferenceResponse> r = client().Baseline(request);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_EQ(r->labels(), wire::LabelsToBytes(CoreLabels(*decoded, BaselineParams{})))
        << "dtype " << static_cast<int>(dtype);
  }
}

TEST_F(BaselineRpcTest, CustomThresholdsAreAppliedAndEchoed) {
  const Grid grid = dog::testing::MakeDemoGrid(96, 96, 11);
  v1::InferenceRequest request = RequestFor(grid);
  request.mutable_baseline()->set_occupancy_threshold(0.9f);
  request.mutable_baseline()->set_mahalanobis_threshold(0.1f);  // static cells move now
  const absl::StatusOr<v1::InferenceResponse> r = client().Baseline(request);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FLOAT_EQ(r->occupancy_threshold(), 0.9f);
  EXPECT_FLOAT_EQ(r->mahalanobis_threshold(), 0.1f);
  const std::vector<uint8_t> custom = CoreLabels(grid, {0.9f, 0.1f});
  EXPECT_EQ(r->labels(), wire::LabelsToBytes(custom));
  EXPECT_NE(custom, CoreLabels(grid, BaselineParams{}));  // the thresholds changed the answer

  // An unreachable distance threshold: nothing is dynamic, no objects.
  request.mutable_baseline()->set_mahalanobis_threshold(1e30f);
  const absl::StatusOr<v1::InferenceResponse> none = client().Baseline(request);
  ASSERT_TRUE(none.ok()) << none.status();
  EXPECT_EQ(std::count(none->labels().begin(), none->labels().end(), char{2}), 0);
  EXPECT_EQ(none->objects_size(), 0);
}

TEST_F(BaselineRpcTest, ObjectsMatchCoreClustering) {
  dog::testing::GridBuilder builder(100, 120);
  builder.Free()
      .AddMovingBox(10, 10, 6, 8, 5.0f, 0.0f)
      .AddMovingBox(60, 70, 5, 5, 0.0f, -4.0f)
      .AddStaticBox(40, 30, 4, 20);
  const Grid grid = builder.Build();
  const absl::StatusOr<v1::InferenceResponse> r = client().Baseline(RequestFor(grid));
  ASSERT_TRUE(r.ok()) << r.status();

  const std::vector<uint8_t> labels = CoreLabels(grid, BaselineParams{});
  absl::StatusOr<std::vector<uint32_t>> ids =
      ClusterDynamicCells(grid.geometry(), labels, ClusterParams{});
  ASSERT_TRUE(ids.ok());
  std::vector<DynamicObject> expected = ExtractObjects(grid, *ids);
  ASSERT_EQ(expected.size(), 2u);
  ASSERT_EQ(r->objects_size(), 2);
  std::vector<uint8_t> scratch(grid.cell_count());
  std::vector<float> distance(grid.cell_count());
  ASSERT_TRUE(ClassifyBaseline(grid, BaselineParams{}, scratch, distance).ok());
  for (int i = 0; i < 2; ++i) {
    const v1::DynamicObject& got = r->objects(i);
    const DynamicObject& want = expected[i];
    EXPECT_EQ(got.id(), want.id);
    EXPECT_EQ(got.cell_count(), want.cells.size());
    EXPECT_DOUBLE_EQ(got.centroid().x_m(), want.centroid.x);
    EXPECT_DOUBLE_EQ(got.centroid().y_m(), want.centroid.y);
    ASSERT_EQ(got.hull_size(), static_cast<int>(want.hull.size()));
    for (int k = 0; k < got.hull_size(); ++k) {
      EXPECT_DOUBLE_EQ(got.hull(k).x_m(), want.hull[k].x);
      EXPECT_DOUBLE_EQ(got.hull(k).y_m(), want.hull[k].y);
    }
    EXPECT_DOUBLE_EQ(got.mean_velocity().vx_mps(), want.mean_vx);
    EXPECT_DOUBLE_EQ(got.mean_velocity().vy_mps(), want.mean_vy);
    EXPECT_DOUBLE_EQ(got.heading_velocity_rad(), want.heading_velocity_rad);
    EXPECT_FALSE(got.has_heading_cnn_rad());
    EXPECT_FLOAT_EQ(got.score(), BaselineObjectScore(want, distance, 3.0f));
  }
  // First object: 6 x 8 cells moving +x; second: 5 x 5 moving -y.
  EXPECT_EQ(r->objects(0).cell_count(), 48u);
  EXPECT_NEAR(r->objects(0).heading_velocity_rad(), 0.0, 0.05);
  EXPECT_EQ(r->objects(1).cell_count(), 25u);
  EXPECT_NEAR(r->objects(1).heading_velocity_rad(), -M_PI / 2, 0.05);
}

TEST_F(BaselineRpcTest, ScoreIsFractionOfStronglyDynamicCells) {
  dog::testing::GridBuilder builder(40, 40);
  builder.Free().AddMovingBox(10, 10, 4, 4, 5.0f, 0.0f);  // distance ~ 5 / sqrt(0.1) ~ 15.8
  const Grid grid = builder.Build();
  v1::InferenceRequest request = RequestFor(grid);
  const absl::StatusOr<v1::InferenceResponse> strong = client().Baseline(request);
  ASSERT_TRUE(strong.ok()) << strong.status();
  ASSERT_EQ(strong->objects_size(), 1);
  EXPECT_FLOAT_EQ(strong->objects(0).score(), 1.0f);             // every cell >= 2 x 3
  request.mutable_baseline()->set_mahalanobis_threshold(10.0f);  // 15.8 < 2 x 10
  const absl::StatusOr<v1::InferenceResponse> weak = client().Baseline(request);
  ASSERT_TRUE(weak.ok()) << weak.status();
  ASSERT_EQ(weak->objects_size(), 1);
  EXPECT_FLOAT_EQ(weak->objects(0).score(), 0.0f);
}

TEST_F(BaselineRpcTest, ClusteringParametersAreApplied) {
  dog::testing::GridBuilder builder(50, 50);
  builder.Free().AddMovingBox(5, 5, 3, 3, 4.0f, 4.0f).AddMovingBox(30, 30, 6, 6, -4.0f, 0.0f);
  const Grid grid = builder.Build();
  v1::InferenceRequest request = RequestFor(grid);
  // Radius 2 holds at most 13 cells: the 3 x 3 box (at most 9) has no core cell for min_pts 10,
  // the 6 x 6 box has.
  request.mutable_clustering()->set_min_pts(10);
  const absl::StatusOr<v1::InferenceResponse> r = client().Baseline(request);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->objects_size(), 1);
  const std::vector<uint8_t> labels = CoreLabels(grid, BaselineParams{});
  const absl::StatusOr<std::vector<uint32_t>> ids =
      ClusterDynamicCells(grid.geometry(), labels, ClusterParams{2.0f, 10});
  ASSERT_TRUE(ids.ok());
  const std::vector<DynamicObject> expected = ExtractObjects(grid, *ids);
  ASSERT_EQ(expected.size(), 1u);
  EXPECT_EQ(r->objects(0).cell_count(), expected[0].cells.size());
  EXPECT_DOUBLE_EQ(r->objects(0).centroid().x_m(), expected[0].centroid.x);
  EXPECT_LT(r->objects(0).centroid().y_m(), grid.geometry().CellCenterY(29));  // the big box
  // Labels are the per-cell decision, unaffected by clustering.
  EXPECT_EQ(std::count(r->labels().begin(), r->labels().end(), char{2}), 9 + 36);
}

TEST_F(BaselineRpcTest, TimingBreakdownIsFilled) {
  const Grid grid = dog::testing::MakeDemoGrid(200, 200, 5);
  const absl::StatusOr<v1::InferenceResponse> r = client().Baseline(RequestFor(grid));
  ASSERT_TRUE(r.ok()) << r.status();
  const v1::StageTiming& t = r->timing();
  EXPECT_GT(t.decode_us(), 0.0);
  EXPECT_GE(t.queue_us(), 0.0);
  EXPECT_GE(t.preprocess_us(), 0.0);
  EXPECT_GT(t.infer_us(), 0.0);
  EXPECT_GT(t.postprocess_us(), 0.0);
  EXPECT_GT(t.encode_us(), 0.0);
  const double parts = t.decode_us() + t.queue_us() + t.preprocess_us() + t.infer_us() +
                       t.postprocess_us() + t.encode_us();
  EXPECT_GE(t.total_us(), parts * 0.999);
  EXPECT_LT(t.total_us(), 60e6);
}

// A Unix domain socket listener (clients on the same host skip the TCP loopback) answers as the
// TCP one does, also where a crashed earlier server left its socket file behind.
class UnixSocketRpcTest : public ServerTest {};

TEST_F(UnixSocketRpcTest, ServesOnAUnixSocketOverAStaleSocketFile) {
  const std::string path = absl::StrCat(::testing::TempDir(), "/dog_uds_", getpid(), ".sock");
  {  // a socket file with nobody listening, as a killed server leaves it
    const int fd = socket(AF_UNIX, SOCK_STREAM, 0);
    ASSERT_GE(fd, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    ASSERT_LT(path.size(), sizeof(addr.sun_path));
    std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
    ASSERT_EQ(bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)), 0);
    close(fd);
  }
  ServerConfig config = TestConfig();
  config.listen = "unix:" + path;
  StartServer(config);
  EXPECT_EQ(server().address(), config.listen);
  EXPECT_EQ(server().port(), 0);
  const Grid grid = dog::testing::MakeDemoGrid(64, 80, 5);
  const absl::StatusOr<v1::InferenceResponse> r = client().Baseline(RequestFor(grid));
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->labels(), wire::LabelsToBytes(CoreLabels(grid, BaselineParams{})));
  TearDown();
  unlink(path.c_str());
}

}  // namespace
}  // namespace dog::server::testing
