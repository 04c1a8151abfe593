// Malformed requests: each is answered with the expected code and a message naming the field,
// and the server keeps answering good requests (DESIGN §7).
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/server/server_fixture.h"
#include "tests/util/grid_builder.h"

namespace dog::server::testing {
namespace {

using ::testing::HasSubstr;

struct BadCase {
  std::string name;
  std::function<void(v1::InferenceRequest*)> mutate;
  absl::StatusCode code;
  std::string message_part;
};

// Overwrites float32 cell `index` of a FLOAT32 plane.
void SetFloat(v1::Plane* plane, std::size_t index, float value) {
  std::string data = plane->data();
  std::memcpy(data.data() + index * sizeof(float), &value, sizeof(float));
  plane->set_data(data);
}

std::vector<BadCase> Cases() {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  using C = absl::StatusCode;
  return {
      {"missing grid", [](auto* r) { r->clear_grid(); }, C::kInvalidArgument,
       "grid: required field is missing"},
      {"rows 0", [](auto* r) { r->mutable_grid()->set_rows(0); }, C::kInvalidArgument,
       "grid.rows: expected 1..4096, got 0"},
      {"rows 5000", [](auto* r) { r->mutable_grid()->set_rows(5000); }, C::kInvalidArgument,
       "grid.rows: expected 1..4096, got 5000"},
      {"cols 0", [](auto* r) { r->mutable_grid()->set_cols(0); }, C::kInvalidArgument, "grid.cols"},
      {"cell size 0", [](auto* r) { r->mutable_grid()->set_cell_size_m(0); }, C::kInvalidArgument,
       "grid.cell_size_m: expected a finite value > 0"},
      {"cell size NaN", [nan](auto* r) { r->mutable_grid()->set_cell_size_m(nan); },
       C::kInvalidArgument, "grid.cell_size_m"},
      {"missing plane", [](auto* r) { r->mutable_grid()->clear_cov_vxy(); }, C::kInvalidArgument,
       "grid.cov_vxy: required plane is missing"},
      {"FLOAT32 byte count",
       [](auto* r) { r->mutable_grid()->mutable_vel_x()->set_data("123456789012"); },
       C::kInvalidArgument, "grid.vel_x.data: expected 14400 bytes (60 x 60 FLOAT32), got 12"},
      {"FLOAT16 byte count",
       [](auto* r) {
         v1::Plane* p = r->mutable_grid()->mutable_var_vy();
         p->set_dtype(v1::PLANE_DTYPE_FLOAT16);  // still 4 bytes per cell
       },
       C::kInvalidArgument, "grid.var_vy.data: expected 7200 bytes (60 x 60 FLOAT16), got 14400"},
      {"UINT8 byte count",
       [](auto* r) {
         v1::Plane* p = r->mutable_grid()->mutable_occ_mass();
         p->set_dtype(v1::PLANE_DTYPE_UINT8);
         p->set_scale(1.0f / 255);
         p->set_data(std::string(3599, '\0'));
       },
       C::kInvalidArgument, "grid.occ_mass.data: expected 3600 bytes (60 x 60 UINT8), got 3599"},
      {"UINT8 scale 0",
       [](auto* r) {
         v1::Plane* p = r->mutable_grid()->mutable_free_mass();
         p->set_dtype(v1::PLANE_DTYPE_UINT8);
         p->set_scale(0.0f);
         p->set_data(std::string(3600, '\0'));
       },
       C::kInvalidArgument, "grid.free_mass.scale"},
      {"unknown dtype 7",
       [](auto* r) {
         r->mutable_grid()->mutable_vel_y()->set_dtype(static_cast<v1::PlaneDtype>(7));
       },
       C::kInvalidArgument, "grid.vel_y.dtype"},
      {"dtype unspecified",
       [](auto* r) { r->mutable_grid()->mutable_vel_y()->set_dtype(v1::PLANE_DTYPE_UNSPECIFIED); },
       C::kInvalidArgument, "grid.vel_y.dtype"},
      {"NaN in vel_x", [nan](auto* r) { SetFloat(r->mutable_grid()->mutable_vel_x(), 77, nan); },
       C::kInvalidArgument, "grid.vel_x"},
      {"Inf in var_vx", [inf](auto* r) { SetFloat(r->mutable_grid()->mutable_var_vx(), 5, inf); },
       C::kInvalidArgument, "grid.var_vx"},
      {"occ > 1", [](auto* r) { SetFloat(r->mutable_grid()->mutable_occ_mass(), 0, 1.5f); },
       C::kInvalidArgument, "grid.occ_mass"},
      {"occ + free > 1",
       [](auto* r) {
         SetFloat(r->mutable_grid()->mutable_occ_mass(), 9, 0.6f);
         SetFloat(r->mutable_grid()->mutable_free_mass(), 9, 0.6f);
       },
       C::kInvalidArgument, "grid.occ_mass + grid.free_mass"},
      {"negative variance",
       [](auto* r) { SetFloat(r->mutable_grid()->mutable_var_vy(), 100, -0.5f); },
       C::kInvalidArgument, "grid.var_vy"},
      {"occupancy threshold NaN",
       [nan](auto* r) { r->mutable_baseline()->set_occupancy_threshold(nan); }, C::kInvalidArgument,
       "baseline.occupancy_threshold"},
      {"occupancy threshold > 1",
       [](auto* r) { r->mutable_baseline()->set_occupancy_threshold(1.5f); }, C::kInvalidArgument,
       "baseline.occupancy_threshold"},
      {"mahalanobis threshold negative",
       [](auto* r) { r->mutable_baseline()->set_mahalanobis_threshold(-1.0f); },
       C::kInvalidArgument, "baseline.mahalanobis_threshold"},
      {"eps 0", [](auto* r) { r->mutable_clustering()->set_eps_cells(0.0f); }, C::kInvalidArgument,
       "clustering.eps_cells"},
      {"eps huge", [](auto* r) { r->mutable_clustering()->set_eps_cells(1e6f); },
       C::kInvalidArgument, "clustering.eps_cells"},
      {"min_pts 0", [](auto* r) { r->mutable_clustering()->set_min_pts(0); }, C::kInvalidArgument,
       "clustering.min_pts"},
  };
}

class BadInputTest : public ServerTest {
 protected:
  void SetUp() override { StartServer(); }
};

TEST_F(BadInputTest, EachMalformedRequestIsRejectedNamingTheFieldAndServingGoesOn) {
  const v1::InferenceRequest good = RequestFor(dog::testing::MakeDemoGrid(60, 60, 9));
  const std::vector<BadCase> cases = Cases();
  ASSERT_GE(cases.size(), 15u);
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.name);
    v1::InferenceRequest bad = good;
    c.mutate(&bad);
    const absl::StatusOr<v1::InferenceResponse> r = client().Baseline(bad);
    EXPECT_EQ(r.status().code(), c.code) << r.status();
    EXPECT_THAT(std::string(r.status().message()), HasSubstr(c.message_part));
    const absl::StatusOr<v1::InferenceResponse> after = client().Baseline(good);
    EXPECT_TRUE(after.ok()) << after.status();
  }
  const std::string metrics = server().metrics().SerializeText();
  EXPECT_THAT(metrics, HasSubstr("dog_rejected_requests_total{reason=\"invalid_grid\"} 18"));
  EXPECT_THAT(metrics, HasSubstr("dog_rejected_requests_total{reason=\"invalid_parameters\"} 6"));
}

TEST_F(BadInputTest, UnknownModelIsNotFoundNamingIt) {
  const absl::StatusOr<v1::ModelInfo> r = client().GetModelInfo("no_such_model");
  EXPECT_EQ(r.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("\"no_such_model\""));
  EXPECT_TRUE(client().GetModelInfo("nuss_baseline").ok());
}

TEST_F(BadInputTest, OversizedMessageIsResourceExhaustedWithAClearMessage) {
  TearDown();
  ServerConfig config = TestConfig();
  config.max_receive_mib = 1;
  StartServer(config);
  // 300 x 300 FLOAT32 x 7 planes = 2.4 MiB > 1 MiB.
  const v1::InferenceRequest big = RequestFor(dog::testing::MakeDemoGrid(300, 300, 1));
  const absl::StatusOr<v1::InferenceResponse> r = client().Baseline(big);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kResourceExhausted) << r.status();
  // gRPC's own message states both sizes: "Received message larger than max (N vs. 1048576)".
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("larger than max"));
  EXPECT_THAT(std::string(r.status().message()), HasSubstr("1048576"));
  const absl::StatusOr<v1::InferenceResponse> small =
      client().Baseline(RequestFor(dog::testing::MakeDemoGrid(60, 60, 1)));
  EXPECT_TRUE(small.ok()) << small.status();
}

}  // namespace
}  // namespace dog::server::testing
