#include "wire/response_codec.h"

#include <cstddef>
#include <cstring>
#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "wire/grid_codec.h"
#include "wire/params_codec.h"

namespace dog::wire {
namespace {

using ::testing::HasSubstr;

TEST(ResponseCodecTest, LabelsRoundTripAndAreChecked) {
  v1::InferenceResponse r;
  r.set_rows(2);
  r.set_cols(3);
  const std::vector<uint8_t> labels = {0, 1, 2, 2, 1, 0};
  r.set_labels(LabelsToBytes(labels));
  const absl::StatusOr<std::vector<uint8_t>> back = LabelsFromResponse(r);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, labels);
  r.set_labels(std::string("\0\1\2\3\0\0", 6));
  EXPECT_THAT(std::string(LabelsFromResponse(r).status().message()), HasSubstr("class 3"));
  r.set_labels("abc");
  EXPECT_THAT(std::string(LabelsFromResponse(r).status().message()), HasSubstr("expected 6 bytes"));
}

TEST(ResponseCodecTest, ProbabilityDefaultsToUint8OverUnitRange) {
  const std::vector<float> p = {0.0f, 0.5f, 1.0f};
  v1::Plane plane;
  SetProbabilityPlane({.values = p}, v1::PLANE_DTYPE_UNSPECIFIED, &plane);
  EXPECT_EQ(plane.dtype(), v1::PLANE_DTYPE_UINT8);
  EXPECT_FLOAT_EQ(plane.scale(), 1.0f / 255.0f);
  EXPECT_FLOAT_EQ(plane.offset(), 0.0f);
  ASSERT_EQ(plane.data().size(), 3u);
  EXPECT_EQ(static_cast<uint8_t>(plane.data()[0]), 0);
  EXPECT_NEAR(static_cast<uint8_t>(plane.data()[1]), 127.5, 0.5);  // 0.5 is half-way
  EXPECT_EQ(static_cast<uint8_t>(plane.data()[2]), 255);
  SetProbabilityPlane({.values = p}, v1::PLANE_DTYPE_FLOAT32, &plane);
  EXPECT_EQ(plane.dtype(), v1::PLANE_DTYPE_FLOAT32);
  EXPECT_EQ(plane.data().size(), 12u);
}

// A servable's quantised plane is what a UINT8 answer carries (the device made it); float answers
// are encoded from the values, and a plane without a quantised twin is quantised here.
TEST(ResponseCodecTest, Uint8AnswerTakesTheQuantisedPlaneAsItIs) {
  const std::vector<float> p = {0.0f, 0.5f, 1.0f, 0.25f};
  const std::vector<uint8_t> q = {1, 2, 3, 4};  // not p: shows which plane was used
  v1::Plane plane;
  SetProbabilityPlane({.values = p, .uint8 = q}, v1::PLANE_DTYPE_UINT8, &plane);
  EXPECT_EQ(plane.dtype(), v1::PLANE_DTYPE_UINT8);
  EXPECT_FLOAT_EQ(plane.scale(), 1.0f / 255.0f);
  EXPECT_EQ(plane.data(), std::string("\1\2\3\4", 4));
  SetProbabilityPlane({.uint8 = q}, v1::PLANE_DTYPE_UNSPECIFIED, &plane);
  EXPECT_EQ(plane.data(), std::string("\1\2\3\4", 4));
  SetProbabilityPlane({.values = p, .uint8 = q}, v1::PLANE_DTYPE_FLOAT16, &plane);
  EXPECT_EQ(plane.data(), EncodePlane(p, PlaneDtype::kFloat16));

  std::vector<std::byte> out(4);
  ASSERT_TRUE(EncodeProbabilityInto({.values = p, .uint8 = q},
                                    ProbabilityEncodingFor(v1::PLANE_DTYPE_UINT8), out));
  EXPECT_EQ(std::to_integer<int>(out[2]), 3);
  ASSERT_TRUE(
      EncodeProbabilityInto({.values = p}, ProbabilityEncodingFor(v1::PLANE_DTYPE_UINT8), out));
  EXPECT_EQ(std::to_integer<int>(out[2]), 255);
  std::vector<std::byte> small(3);
  EXPECT_FALSE(EncodeProbabilityInto({.values = p, .uint8 = q},
                                     ProbabilityEncodingFor(v1::PLANE_DTYPE_UINT8), small));
  std::vector<std::byte> floats(16);
  ASSERT_TRUE(EncodeProbabilityInto({.values = p, .uint8 = q},
                                    ProbabilityEncodingFor(v1::PLANE_DTYPE_FLOAT32), floats));
  float third = 0.0f;
  std::memcpy(&third, floats.data() + 8, 4);
  EXPECT_EQ(third, 1.0f);
}

TEST(ResponseCodecTest, ObjectRoundTrip) {
  DynamicObject o;
  o.id = 3;
  o.cells = {5, 6, 7};
  o.hull = {{0, 0}, {1, 0}, {1, 1}};
  o.centroid = {0.5, 0.25};
  o.mean_vx = 2.0;
  o.mean_vy = -1.0;
  o.heading_velocity_rad = -0.4636;
  o.score = 0.75f;
  v1::DynamicObject msg;
  ObjectToProto(o, &msg);
  EXPECT_EQ(msg.cell_count(), 3u);
  EXPECT_FALSE(msg.has_heading_cnn_rad());
  const DynamicObject back = ObjectFromProto(msg);
  EXPECT_EQ(back.id, 3u);
  ASSERT_EQ(back.hull.size(), 3u);
  EXPECT_DOUBLE_EQ(back.hull[2].y, 1.0);
  EXPECT_DOUBLE_EQ(back.mean_vy, -1.0);
  EXPECT_FLOAT_EQ(back.score, 0.75f);
  o.heading_cnn_rad = 1.0;
  ObjectToProto(o, &msg);
  EXPECT_TRUE(msg.has_heading_cnn_rad());
}

TEST(ParamsCodecTest, DefaultsAndRangeChecks) {
  const BaselineParams defaults{0.6f, 2.5f};
  v1::BaselineParams msg;
  absl::StatusOr<BaselineParams> p = BaselineParamsFromProto(msg, defaults);
  ASSERT_TRUE(p.ok());
  EXPECT_FLOAT_EQ(p->occupancy_threshold, 0.6f);
  msg.set_mahalanobis_threshold(0.0f);  // set to 0 is not "unset"
  p = BaselineParamsFromProto(msg, defaults);
  ASSERT_TRUE(p.ok());
  EXPECT_FLOAT_EQ(p->mahalanobis_threshold, 0.0f);
  msg.set_occupancy_threshold(-0.1f);
  EXPECT_THAT(std::string(BaselineParamsFromProto(msg, defaults).status().message()),
              HasSubstr("baseline.occupancy_threshold: expected a finite value in [0, 1]"));
  v1::ClusterParams cmsg;
  cmsg.set_min_pts(kMaxMinPts + 1);
  EXPECT_THAT(std::string(ClusterParamsFromProto(cmsg, {}).status().message()),
              HasSubstr("clustering.min_pts"));
}

}  // namespace
}  // namespace dog::wire
