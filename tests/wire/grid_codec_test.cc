#include "wire/grid_codec.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/util/grid_builder.h"

namespace dog::wire {
namespace {

using ::testing::HasSubstr;

Grid Demo(int rows = 40, int cols = 50) { return dog::testing::MakeDemoGrid(rows, cols, 3); }

TEST(GridCodecTest, Float32RoundTripIsExact) {
  Grid grid = Demo();
  grid.timestamp_us = 123456789;
  grid.frame_index = 42;
  grid.source_id = "unit";
  grid.ego = {1.5, -2.5, 0.25};
  grid.set_origin(-3.0, 3.0);
  const v1::DogGrid msg = GridToProto(grid, PlaneDtype::kFloat32);
  EXPECT_EQ(msg.vel_x().data().size(), 40u * 50u * 4u);
  const absl::StatusOr<Grid> back = GridFromProto(msg);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->rows(), 40);
  EXPECT_EQ(back->cols(), 50);
  EXPECT_EQ(back->timestamp_us, 123456789);
  EXPECT_EQ(back->frame_index, 42u);
  EXPECT_EQ(back->source_id, "unit");
  EXPECT_DOUBLE_EQ(back->ego.yaw_rad, 0.25);
  EXPECT_DOUBLE_EQ(back->geometry().origin_x_m, -3.0);
  EXPECT_DOUBLE_EQ(back->geometry().origin_y_m, 3.0);
  for (int c = 0; c < kNumChannels; ++c) {
    const auto ch = static_cast<Channel>(c);
    const auto a = grid.plane(ch);
    const auto b = back->plane(ch);
    ASSERT_EQ(std::memcmp(a.data(), b.data(), a.size_bytes()), 0) << ChannelName(ch);
  }
}

TEST(GridCodecTest, LossyDtypesRoundTripWithinTheirResolution) {
  const Grid grid = Demo();
  for (PlaneDtype dtype : {PlaneDtype::kFloat16, PlaneDtype::kUint8}) {
    const v1::DogGrid msg = GridToProto(grid, dtype);
    EXPECT_EQ(msg.occ_mass().data().size(), 40u * 50u * DtypeSize(dtype));
    const absl::StatusOr<Grid> back = GridFromProto(msg);
    ASSERT_TRUE(back.ok()) << back.status();
    for (int c = 0; c < kNumChannels; ++c) {
      const auto ch = static_cast<Channel>(c);
      const auto a = grid.plane(ch);
      const auto b = back->plane(ch);
      float lo = a[0], hi = a[0];
      for (float v : a) lo = std::min(lo, v), hi = std::max(hi, v);
      // FLOAT16: 11 significant bits; UINT8: half a step of the plane's [min, max] map.
      const float range =
          ch == Channel::kOccMass || ch == Channel::kFreeMass ? 1.0f : std::max(hi - lo, 1.0f);
      for (std::size_t i = 0; i < a.size(); ++i) {
        const float tol = dtype == PlaneDtype::kFloat16 ? std::abs(a[i]) * 1e-3f + 1e-6f
                                                        : range / 255.0f * 0.5f + 1e-5f;
        ASSERT_NEAR(a[i], b[i], tol) << ChannelName(ch) << " cell " << i;
      }
    }
  }
}

TEST(GridCodecTest, KeptWirePlanesHoldTheBytesTheyWereDecodedFrom) {
  const Grid grid = Demo();
  for (PlaneDtype dtype : {PlaneDtype::kFloat16, PlaneDtype::kUint8}) {
    v1::DogGrid msg = GridToProto(grid, dtype);
    SetPlane(grid.plane(Channel::kCovVxy), PlaneDtype::kFloat32, msg.mutable_cov_vxy());
    EXPECT_EQ(GridFromProto(msg)->wire_planes(), nullptr);  // only on request
    const absl::StatusOr<Grid> kept = GridFromProto(msg, {}, KeepWirePlanes::kYes);
    ASSERT_TRUE(kept.ok()) << kept.status();
    const WirePlanes* wire = kept->wire_planes();
    ASSERT_NE(wire, nullptr);
    if (dtype == PlaneDtype::kUint8) {
      // Validation checked the masses on their bytes: every UINT8 plane waits for a reader.
      EXPECT_TRUE(kept->is_pending(Channel::kOccMass));
      EXPECT_TRUE(kept->is_pending(Channel::kFreeMass));
      EXPECT_TRUE(kept->is_pending(Channel::kVelX));
      EXPECT_TRUE(kept->is_pending(Channel::kVarVy));
      EXPECT_FALSE(kept->is_pending(Channel::kCovVxy));  // FLOAT32
    } else {
      for (int c = 0; c < kNumChannels; ++c)
        EXPECT_FALSE(kept->is_pending(static_cast<Channel>(c)));
    }
    // Pending or not, every cell and plane reads as the eager decoder's, bit for bit; reading a
    // cell decodes nothing.
    const Grid eager = *GridFromProto(msg);
    for (int c = 0; c < kNumChannels; ++c) {
      const auto ch = static_cast<Channel>(c);
      const bool pending = kept->is_pending(ch);
      for (std::size_t i = 0; i < kept->cell_count(); i += 7) {
        ASSERT_EQ(std::bit_cast<uint32_t>(kept->value(ch, i)),
                  std::bit_cast<uint32_t>(eager.plane(ch)[i]))
            << c << " " << i;
      }
      EXPECT_EQ(kept->is_pending(ch), pending);
    }
    for (int c = 0; c < kNumChannels; ++c) {
      const auto a = kept->plane(static_cast<Channel>(c));
      const auto b = eager.plane(static_cast<Channel>(c));
      EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size_bytes()), 0) << c;
    }
    for (int c = 0; c < kNumChannels; ++c) {
      const auto ch = static_cast<Channel>(c);
      SCOPED_TRACE(ChannelName(ch));
      if (ch == Channel::kCovVxy) {
        EXPECT_EQ(wire->dtype[c], PlaneDtype::kFloat32);
        EXPECT_TRUE(wire->bytes[c].empty());  // the backend takes the float plane
        continue;
      }
      ASSERT_EQ(wire->dtype[c], dtype);
      std::vector<float> decoded(kept->cell_count());
      ASSERT_TRUE(DecodePlane(WirePlaneView{dtype, wire->bytes[c], wire->scale[c], wire->offset[c]},
                              "p", decoded)
                      .ok());
      const auto plane = kept->plane(ch);
      EXPECT_EQ(std::memcmp(decoded.data(), plane.data(), plane.size_bytes()), 0);
    }
  }
  // All FLOAT32: nothing to keep.
  EXPECT_EQ(GridFromProto(GridToProto(grid), {}, KeepWirePlanes::kYes)->wire_planes(), nullptr);
}

// A grid kept for an uploading backend is refused exactly as the eager decoder refuses it, though
// its UINT8 masses are checked on their bytes.
TEST(GridCodecTest, KeptWirePlanesAreValidatedLikeDecodedOnes) {
  Grid grid = Demo();
  grid.at(Channel::kOccMass, 7, 9) = 0.8f;
  grid.at(Channel::kFreeMass, 7, 9) = 0.6f;  // sum 1.4
  grid.at(Channel::kOccMass, 8, 1) = 0.9f;
  grid.at(Channel::kFreeMass, 8, 1) = 0.9f;  // a later offender, not named
  const v1::DogGrid bad_sum = GridToProto(grid, PlaneDtype::kUint8);
  const absl::Status eager = GridFromProto(bad_sum).status();
  ASSERT_EQ(eager.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(eager.message()), ::testing::HasSubstr("cell (row 7, col 9) sums to"));
  EXPECT_EQ(GridFromProto(bad_sum, {}, KeepWirePlanes::kYes).status(), eager);

  // A mass map reaching beyond [0, 1] makes validation read (and so decode) that plane.
  v1::DogGrid wide = GridToProto(Demo(), PlaneDtype::kUint8);
  wide.mutable_occ_mass()->set_scale(2.0f / 255.0f);
  const absl::Status wide_eager = GridFromProto(wide).status();
  EXPECT_EQ(wide_eager.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(GridFromProto(wide, {}, KeepWirePlanes::kYes).status(), wide_eager);

  // One UINT8 mass next to a FLOAT32 one: the sum is checked on the decoded planes.
  v1::DogGrid mixed = bad_sum;
  SetPlane(grid.plane(Channel::kFreeMass), PlaneDtype::kFloat32, mixed.mutable_free_mass());
  const absl::Status mixed_eager = GridFromProto(mixed).status();
  EXPECT_EQ(mixed_eager.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(GridFromProto(mixed, {}, KeepWirePlanes::kYes).status(), mixed_eager);
}

TEST(GridCodecTest, ByteCountMessageNamesFieldShapeAndDtype) {
  v1::DogGrid msg = GridToProto(dog::testing::MakeDemoGrid(600, 600, 1));
  msg.mutable_vel_x()->set_data("123456789012");
  const absl::StatusOr<Grid> r = GridFromProto(msg);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(r.status().message(),
            "grid.vel_x.data: expected 1440000 bytes (600 x 600 FLOAT32), got 12");
}

TEST(GridCodecTest, MissingPlaneIsNamed) {
  v1::DogGrid msg = GridToProto(Demo());
  msg.clear_cov_vxy();
  EXPECT_EQ(GridFromProto(msg).status().message(), "grid.cov_vxy: required plane is missing");
}

TEST(GridCodecTest, GeometryIsCheckedBeforeAnyAllocation) {
  // A 4096 x 4096 header with tiny planes must fail on the byte count, not allocate 470 MB.
  v1::DogGrid msg = GridToProto(Demo(2, 2));
  msg.set_rows(4096);
  msg.set_cols(4096);
  const absl::StatusOr<Grid> r = GridFromProto(msg);
  EXPECT_THAT(std::string(r.status().message()),
              HasSubstr("grid.occ_mass.data: expected 67108864 bytes (4096 x 4096 FLOAT32)"));
  msg.set_rows(4097);
  EXPECT_EQ(GridFromProto(msg).status().message(), "grid.rows: expected 1..4096, got 4097");
  msg.set_rows(2);
  msg.set_cols(2);
  msg.set_cell_size_m(-1.0f);
  EXPECT_THAT(std::string(GridFromProto(msg).status().message()),
              HasSubstr("grid.cell_size_m: expected a finite value > 0"));
  msg.set_cell_size_m(std::numeric_limits<float>::infinity());
  EXPECT_THAT(std::string(GridFromProto(msg).status().message()), HasSubstr("grid.cell_size_m"));
}

TEST(GridCodecTest, DtypeAndUint8MapAreChecked) {
  v1::DogGrid msg = GridToProto(Demo(), PlaneDtype::kUint8);
  v1::DogGrid bad = msg;
  bad.mutable_vel_y()->set_dtype(static_cast<v1::PlaneDtype>(7));
  EXPECT_EQ(GridFromProto(bad).status().message(),
            "grid.vel_y.dtype: expected FLOAT32 (1), FLOAT16 (2) or UINT8 (3), got 7 (unknown)");
  bad = msg;
  bad.mutable_var_vx()->set_scale(0.0f);
  EXPECT_THAT(std::string(GridFromProto(bad).status().message()),
              HasSubstr("grid.var_vx.scale: expected a finite value > 0 for UINT8"));
  bad = msg;
  bad.mutable_var_vx()->set_offset(std::numeric_limits<float>::quiet_NaN());
  EXPECT_THAT(std::string(GridFromProto(bad).status().message()), HasSubstr("grid.var_vx.offset"));
}

TEST(GridCodecTest, ValuesAreValidated) {
  Grid grid = Demo();
  grid.at(Channel::kVelX, 3, 4) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THAT(std::string(GridFromProto(GridToProto(grid)).status().message()),
              HasSubstr("grid.vel_x"));
  grid = Demo();
  grid.at(Channel::kVarVy, 1, 1) = -1.0f;
  EXPECT_THAT(std::string(GridFromProto(GridToProto(grid)).status().message()),
              HasSubstr("grid.var_vy"));
}

TEST(GridCodecTest, SetPlaneAndViewOfRoundTrip) {
  const std::vector<float> values = {-2.0f, 0.0f, 1.25f, 7.5f};
  for (PlaneDtype dtype : {PlaneDtype::kFloat32, PlaneDtype::kFloat16, PlaneDtype::kUint8}) {
    v1::Plane plane;
    SetPlane(values, dtype, &plane);
    EXPECT_EQ(static_cast<int>(plane.dtype()), static_cast<int>(dtype));
    std::vector<float> out(values.size());
    ASSERT_TRUE(DecodePlane(ViewOf(plane), "p", out).ok());
    for (std::size_t i = 0; i < values.size(); ++i) {
      EXPECT_NEAR(out[i], values[i], dtype == PlaneDtype::kUint8 ? 9.5f / 255 : 1e-3f);
    }
  }
}

// A region for the resolver tests: a plane's reference is resolved against `bytes`.
struct FakeRegion {
  std::string name = "r";
  std::string bytes;
  int calls = 0;
  std::shared_ptr<const void> owner;  // given to the decoder with every plane when set
  absl::StatusOr<SharedPlaneBytes> operator()(const v1::SharedMemoryRef& ref, uint64_t length,
                                              std::string_view field) {
    ++calls;
    if (ref.region() != name) {
      return absl::NotFoundError(absl::StrCat(std::string(field), ".region: unknown"));
    }
    if (ref.offset() > bytes.size() || length > bytes.size() - ref.offset()) {
      return absl::InvalidArgumentError(absl::StrCat(std::string(field), ".offset: outside"));
    }
    return SharedPlaneBytes{std::string_view(bytes).substr(ref.offset(), length), owner};
  }
};

// Moves every plane's bytes of `msg` into `region`, one after the other.
void MoveToRegion(v1::DogGrid* msg, FakeRegion* region) {
  for (v1::Plane* plane : {msg->mutable_occ_mass(), msg->mutable_free_mass(), msg->mutable_vel_x(),
                           msg->mutable_vel_y(), msg->mutable_var_vx(), msg->mutable_var_vy(),
                           msg->mutable_cov_vxy()}) {
    plane->mutable_shared_memory()->set_region(region->name);
    plane->mutable_shared_memory()->set_offset(region->bytes.size());
    region->bytes += plane->data();
    plane->clear_data();
  }
}

TEST(GridCodecTest, SharedMemoryPlanesDecodeLikeInBandPlanes) {
  const Grid grid = Demo();
  for (PlaneDtype dtype : {PlaneDtype::kFloat32, PlaneDtype::kFloat16, PlaneDtype::kUint8}) {
    for (KeepWirePlanes keep : {KeepWirePlanes::kNo, KeepWirePlanes::kYes}) {
      const v1::DogGrid in_band = GridToProto(grid, dtype);
      v1::DogGrid shared = in_band;
      FakeRegion region;
      region.bytes = "padding";  // planes need not start at offset 0
      MoveToRegion(&shared, &region);
      const auto resolve = [&region](const v1::SharedMemoryRef& ref, uint64_t length,
                                     std::string_view field) { return region(ref, length, field); };
      const SharedMemoryResolver resolver(resolve);
      absl::StatusOr<Grid> a = GridFromProto(in_band, {}, keep);
      absl::StatusOr<Grid> b = GridFromProto(shared, {}, keep, &resolver);
      ASSERT_TRUE(a.ok()) << a.status();
      ASSERT_TRUE(b.ok()) << b.status();
      EXPECT_EQ(region.calls, kNumChannels);
      // Nothing refers to the region afterwards: overwrite it before reading the planes.
      std::fill(region.bytes.begin(), region.bytes.end(), '\xff');
      for (int c = 0; c < kNumChannels; ++c) {
        const auto ch = static_cast<Channel>(c);
        const auto pa = std::as_const(*a).plane(ch);
        const auto pb = std::as_const(*b).plane(ch);
        ASSERT_EQ(std::memcmp(pa.data(), pb.data(), pa.size_bytes()), 0)
            << ChannelName(ch) << " " << DtypeName(dtype);
      }
    }
  }
}

TEST(GridCodecTest, KeptUint8PlanesInSharedMemoryAreReadInPlace) {
  const Grid grid = Demo();
  for (PlaneDtype dtype : {PlaneDtype::kUint8, PlaneDtype::kFloat16}) {
    const v1::DogGrid in_band = GridToProto(grid, dtype);
    v1::DogGrid shared = in_band;
    FakeRegion region;
    region.owner = std::make_shared<int>(1);
    MoveToRegion(&shared, &region);
    const auto resolve = [&region](const v1::SharedMemoryRef& ref, uint64_t length,
                                   std::string_view field) { return region(ref, length, field); };
    const SharedMemoryResolver resolver(resolve);
    absl::StatusOr<Grid> kept = GridFromProto(shared, {}, KeepWirePlanes::kYes, &resolver);
    ASSERT_TRUE(kept.ok()) << kept.status();
    const WirePlanes* wire = kept->wire_planes();
    ASSERT_NE(wire, nullptr);
    for (int c = 0; c < kNumChannels; ++c) {
      const uint64_t offset = shared.occ_mass().shared_memory().offset() +
                              static_cast<uint64_t>(c) * grid.cell_count() * DtypeSize(dtype);
      if (dtype == PlaneDtype::kUint8) {
        // A view of the region, not a copy; the owner is held for as long as the grid is.
        EXPECT_EQ(wire->view(c).data(), region.bytes.data() + offset) << c;
        EXPECT_TRUE(wire->bytes[c].empty()) << c;
      } else {
        EXPECT_NE(wire->view(c).data(), region.bytes.data() + offset) << c;  // copied
        EXPECT_EQ(wire->view(c),
                  std::string_view(region.bytes).substr(offset, wire->view(c).size()));
      }
    }
    EXPECT_EQ(wire->keep_alive.size(), dtype == PlaneDtype::kUint8 ? 1u : 0u);
    EXPECT_EQ(region.owner.use_count(), dtype == PlaneDtype::kUint8 ? 2 : 1);
    // The pending planes decode from the region like the in-band grid's planes.
    absl::StatusOr<Grid> expected = GridFromProto(in_band);
    ASSERT_TRUE(expected.ok());
    for (int c = 0; c < kNumChannels; ++c) {
      const auto ch = static_cast<Channel>(c);
      const auto a = std::as_const(*expected).plane(ch);
      const auto b = std::as_const(*kept).plane(ch);
      ASSERT_EQ(std::memcmp(a.data(), b.data(), a.size_bytes()), 0) << ChannelName(ch);
    }
    kept = absl::UnknownError("released");
    EXPECT_EQ(region.owner.use_count(), 1);
  }
}

TEST(GridCodecTest, SharedMemoryReferencesAreCheckedAndNamed) {
  const Grid grid = Demo();
  v1::DogGrid msg = GridToProto(grid, PlaneDtype::kUint8);
  FakeRegion region;
  MoveToRegion(&msg, &region);
  const auto resolve = [&region](const v1::SharedMemoryRef& ref, uint64_t length,
                                 std::string_view field) { return region(ref, length, field); };
  const SharedMemoryResolver resolver(resolve);

  // No resolver: refused, not read as an empty plane.
  absl::StatusOr<Grid> none = GridFromProto(msg, {}, KeepWirePlanes::kNo, nullptr);
  EXPECT_EQ(none.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(none.status().message(), HasSubstr("grid.occ_mass.shared_memory"));

  v1::DogGrid both = msg;
  both.mutable_vel_x()->set_data("x");
  absl::StatusOr<Grid> r = GridFromProto(both, {}, KeepWirePlanes::kNo, &resolver);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(r.status().message(), HasSubstr("grid.vel_x: expected data or shared_memory"));

  v1::DogGrid unknown = msg;
  unknown.mutable_var_vy()->mutable_shared_memory()->set_region("other");
  r = GridFromProto(unknown, {}, KeepWirePlanes::kNo, &resolver);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(r.status().message(), HasSubstr("grid.var_vy.shared_memory.region"));

  v1::DogGrid outside = msg;
  outside.mutable_cov_vxy()->mutable_shared_memory()->set_offset(region.bytes.size() - 10);
  r = GridFromProto(outside, {}, KeepWirePlanes::kNo, &resolver);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(r.status().message(), HasSubstr("grid.cov_vxy.shared_memory.offset"));

  // Values in shared memory are validated like in-band ones: an occupancy mass byte of 255 with
  // a map onto [0, 2] is 2.0, outside [0, 1].
  v1::DogGrid bad = msg;
  bad.mutable_occ_mass()->set_scale(2.0f / 255.0f);
  region.bytes[bad.occ_mass().shared_memory().offset()] = static_cast<char>(255);
  r = GridFromProto(bad, {}, KeepWirePlanes::kNo, &resolver);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(r.status().message(), HasSubstr("grid.occ_mass"));
}

}  // namespace
}  // namespace dog::wire
