#include "core/grid/grid.h"

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <tuple>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dog {
namespace {

using ::testing::HasSubstr;

GridGeometry Geometry(int rows, int cols, float cell = 0.15f) {
  return GridGeometry{.rows = rows, .cols = cols, .cell_size_m = cell};
}

std::string Message(const absl::Status& status) { return std::string(status.message()); }

TEST(GridCreate, AllZeroPlanesOfTheRightSize) {
  absl::StatusOr<Grid> grid = Grid::Create(Geometry(3, 5));
  ASSERT_TRUE(grid.ok()) << grid.status();
  EXPECT_EQ(grid->rows(), 3);
  EXPECT_EQ(grid->cols(), 5);
  EXPECT_EQ(grid->cell_count(), 15u);
  for (int c = 0; c < kNumChannels; ++c) {
    const auto plane = grid->plane(static_cast<Channel>(c));
    ASSERT_EQ(plane.size(), 15u);
    for (float v : plane) EXPECT_EQ(v, 0.0f);
  }
}

TEST(GridCreate, AtIsRowMajor) {
  Grid grid = *Grid::Create(Geometry(2, 3));
  grid.at(Channel::kVelY, 1, 2) = 7.0f;
  EXPECT_EQ(grid.plane(Channel::kVelY)[1 * 3 + 2], 7.0f);
  EXPECT_EQ(grid.plane(Channel::kVelX)[5], 0.0f);
}

TEST(GridCreate, LimitsAccepted) {
  EXPECT_TRUE(Grid::Create(Geometry(1, 1)).ok());
  EXPECT_TRUE(Grid::Create(Geometry(kMaxGridDim, 1)).ok());
  EXPECT_TRUE(Grid::Create(Geometry(1, kMaxGridDim)).ok());
}

TEST(GridCreate, RejectsRowsOutOfRange) {
  for (int rows : {0, -1, kMaxGridDim + 1}) {
    const absl::Status status = Grid::Create(Geometry(rows, 10)).status();
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(Message(status), HasSubstr("rows: expected 1..4096, got " + std::to_string(rows)));
  }
}

TEST(GridCreate, RejectsColsOutOfRange) {
  for (int cols : {0, -7, kMaxGridDim + 1}) {
    const absl::Status status = Grid::Create(Geometry(10, cols)).status();
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(Message(status), HasSubstr("cols: expected 1..4096, got " + std::to_string(cols)));
  }
}

TEST(GridCreate, RejectsBadCellSize) {
  for (float cell : {0.0f, -0.15f, std::numeric_limits<float>::infinity(),
                     std::numeric_limits<float>::quiet_NaN()}) {
    const absl::Status status = Grid::Create(Geometry(10, 10, cell)).status();
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << cell;
    EXPECT_THAT(Message(status), HasSubstr("cell_size_m: expected a finite value > 0"));
  }
}

TEST(GridCreate, RejectsNonFiniteOrigin) {
  GridGeometry g = Geometry(4, 4);
  g.origin_x_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(Message(Grid::Create(g).status()), HasSubstr("origin.x_m"));
  g.origin_x_m = 0.0;
  g.origin_y_m = -std::numeric_limits<double>::infinity();
  EXPECT_THAT(Message(Grid::Create(g).status()), HasSubstr("origin.y_m"));
}

// CreateForOverwrite checks the geometry exactly as Create does; only the zeroing is skipped.
TEST(GridCreateForOverwrite, PlanesOfTheRightSizeAndTheSameGeometryChecks) {
  absl::StatusOr<Grid> grid = Grid::CreateForOverwrite(Geometry(3, 5));
  ASSERT_TRUE(grid.ok()) << grid.status();
  for (int c = 0; c < kNumChannels; ++c) {
    EXPECT_EQ(grid->plane(static_cast<Channel>(c)).size(), 15u);
  }
  for (const GridGeometry& bad :
       {Geometry(0, 5), Geometry(3, kMaxGridDim + 1), Geometry(3, 5, 0.0f),
        GridGeometry{.rows = 3,
        .cols = 5,
        .cell_size_m = 0.15f,
        .origin_x_m = std::numeric_limits<double>::quiet_NaN()}}) {
    const absl::StatusOr<Grid> created = Grid::Create(bad);
    const absl::StatusOr<Grid> overwrite = Grid::CreateForOverwrite(bad);
    ASSERT_FALSE(created.ok());
    EXPECT_EQ(overwrite.status(), created.status());
  }
}

TEST(GridGeometry, CellCentres) {
  GridGeometry g = Geometry(600, 600);
  g.origin_x_m = -45.0;
  g.origin_y_m = 45.0;
  EXPECT_DOUBLE_EQ(g.CellCenterX(0), -45.0 + 0.5 * double{0.15f});
  EXPECT_DOUBLE_EQ(g.CellCenterY(0), 45.0 - 0.5 * double{0.15f});
  EXPECT_DOUBLE_EQ(g.CellCenterX(599), -45.0 + 599.5 * double{0.15f});
  EXPECT_DOUBLE_EQ(g.CellCenterY(599), 45.0 - 599.5 * double{0.15f});
}

TEST(GridCopy, CopiesPlanesAndMetadata) {
  Grid a = *Grid::Create(Geometry(2, 2));
  a.at(Channel::kOccMass, 0, 1) = 0.5f;
  a.timestamp_us = 42;
  a.source_id = "cam";
  a.set_origin(1.0, 2.0);
  Grid b = a;
  a.at(Channel::kOccMass, 0, 1) = 0.9f;
  EXPECT_EQ(b.at(Channel::kOccMass, 0, 1), 0.5f);
  EXPECT_EQ(b.timestamp_us, 42);
  EXPECT_EQ(b.source_id, "cam");
  EXPECT_EQ(b.geometry().origin_x_m, 1.0);
  EXPECT_EQ(b.geometry().origin_y_m, 2.0);
}

TEST(GridWirePlanes, SharedByCopiesAndDroppedByEveryMutableAccess) {
  Grid a = *Grid::Create(Geometry(2, 2));
  EXPECT_EQ(a.wire_planes(), nullptr);
  auto wire = std::make_shared<WirePlanes>();
  a.set_wire_planes(wire);
  const Grid copy = a;
  EXPECT_EQ(copy.wire_planes(), wire.get());
  std::ignore = std::as_const(a).plane(Channel::kVelX);  // reading keeps them
  EXPECT_EQ(std::as_const(a).at(Channel::kVelX, 0, 0), 0.0f);
  EXPECT_EQ(a.wire_planes(), wire.get());
  a.at(Channel::kVelX, 1, 1) = 3.0f;  // the planes no longer match the wire bytes
  EXPECT_EQ(a.wire_planes(), nullptr);
  EXPECT_EQ(copy.wire_planes(), wire.get());
  Grid b = copy;
  std::ignore = b.plane(Channel::kOccMass);  // a mutable span may be written through
  EXPECT_EQ(b.wire_planes(), nullptr);
}

// A grid whose channel kVelX is pending: UINT8 bytes q = cell index % 256, map 0.5 q - 3.
Grid PendingVelX(int rows, int cols) {
  Grid g = *Grid::CreateForOverwrite(Geometry(rows, cols));
  for (int c = 0; c < kNumChannels; ++c) {
    if (c != static_cast<int>(Channel::kVelX)) {
      for (float& v : g.plane(static_cast<Channel>(c))) v = 0.25f;
    }
  }
  auto wire = std::make_shared<WirePlanes>();
  wire->dtype.fill(PlaneDtype::kFloat32);
  const int x = static_cast<int>(Channel::kVelX);
  wire->dtype[x] = PlaneDtype::kUint8;
  wire->scale[x] = 0.5f;
  wire->offset[x] = -3.0f;
  for (std::size_t i = 0; i < g.cell_count(); ++i)
    wire->bytes[x].push_back(static_cast<char>(i % 256));
  g.set_wire_planes(std::move(wire));
  g.DecodeOnFirstRead(Channel::kVelX);
  return g;
}

float ExpectedVelX(std::size_t i) { return -3.0f + 0.5f * static_cast<float>(i % 256); }

TEST(GridPendingPlanes, DecodedOnFirstReadAndOnlyThen) {
  const Grid g = PendingVelX(20, 30);
  EXPECT_TRUE(g.is_pending(Channel::kVelX));
  EXPECT_EQ(g.plane(Channel::kOccMass)[0], 0.25f);  // other planes do not decode it
  EXPECT_TRUE(g.is_pending(Channel::kVelX));
  // One cell at a time: the pending plane's values, and it stays pending.
  for (std::size_t i = 0; i < g.cell_count(); ++i)
    ASSERT_EQ(g.value(Channel::kVelX, i), ExpectedVelX(i));
  EXPECT_EQ(g.value(Channel::kOccMass, 5), 0.25f);
  EXPECT_TRUE(g.is_pending(Channel::kVelX));
  const std::span<const float> vx = g.plane(Channel::kVelX);
  EXPECT_FALSE(g.is_pending(Channel::kVelX));
  for (std::size_t i = 0; i < vx.size(); ++i) ASSERT_EQ(vx[i], ExpectedVelX(i)) << i;
  EXPECT_EQ(g.at(Channel::kVelX, 1, 2), ExpectedVelX(32));
  EXPECT_NE(g.wire_planes(), nullptr);  // reading keeps the wire planes
}

TEST(GridPendingPlanes, Float16CellsReadAsTheirPlane) {
  Grid g = *Grid::Create(Geometry(3, 4));
  auto wire = std::make_shared<WirePlanes>();
  wire->dtype.fill(PlaneDtype::kFloat32);
  const int y = static_cast<int>(Channel::kVelY);
  wire->dtype[y] = PlaneDtype::kFloat16;
  std::vector<float> want;
  for (std::size_t i = 0; i < g.cell_count(); ++i) {
    want.push_back(HalfToFloat(FloatToHalf(-7.3f + 1.37f * static_cast<float>(i))));
  }
  wire->bytes[y] = EncodePlane(want, PlaneDtype::kFloat16);
  g.set_wire_planes(std::move(wire));
  g.DecodeOnFirstRead(Channel::kVelY);
  const Grid& read = g;
  for (std::size_t i = 0; i < g.cell_count(); ++i)
    EXPECT_EQ(read.value(Channel::kVelY, i), want[i]);
  EXPECT_TRUE(read.is_pending(Channel::kVelY));
  for (std::size_t i = 0; i < g.cell_count(); ++i)
    EXPECT_EQ(read.plane(Channel::kVelY)[i], want[i]);
}

TEST(GridPendingPlanes, CopiesAndWritesDecodeFirst) {
  Grid g = PendingVelX(20, 30);
  const Grid copy = g;  // the copy never shares pending state
  EXPECT_FALSE(g.is_pending(Channel::kVelX));
  EXPECT_FALSE(copy.is_pending(Channel::kVelX));
  EXPECT_EQ(copy.plane(Channel::kVelX)[300], ExpectedVelX(300));
  Grid h = PendingVelX(20, 30);
  h.plane(Channel::kOccMass)[0] = 0.5f;  // a write decodes what is pending and drops the wire
  EXPECT_FALSE(h.is_pending(Channel::kVelX));
  EXPECT_EQ(h.wire_planes(), nullptr);
  EXPECT_EQ(h.plane(Channel::kVelX)[299], ExpectedVelX(299));
  Grid moved = PendingVelX(20, 30);
  const Grid target = std::move(moved);  // a move keeps it pending
  EXPECT_TRUE(target.is_pending(Channel::kVelX));
  EXPECT_EQ(target.plane(Channel::kVelX)[5], ExpectedVelX(5));
}

TEST(GridPendingPlanes, ConcurrentFirstReadsAgree) {
  const Grid g = PendingVelX(300, 300);
  std::vector<std::thread> readers;
  std::vector<float> sums(8, 0.0f);
  for (int t = 0; t < 8; ++t) {
    readers.emplace_back([&g, &sums, t] {
      float sum = 0.0f;
      for (float v : g.plane(Channel::kVelX)) sum += v;
      sums[t] = sum;
    });
  }
  for (std::thread& r : readers) r.join();
  for (float s : sums) EXPECT_EQ(s, sums[0]);
  float want = 0.0f;
  for (std::size_t i = 0; i < g.cell_count(); ++i) want += ExpectedVelX(i);
  EXPECT_EQ(sums[0], want);
}

TEST(ChannelName, WireNames) {
  EXPECT_EQ(ChannelName(Channel::kOccMass), "occ_mass");
  EXPECT_EQ(ChannelName(Channel::kFreeMass), "free_mass");
  EXPECT_EQ(ChannelName(Channel::kVelX), "vel_x");
  EXPECT_EQ(ChannelName(Channel::kVelY), "vel_y");
  EXPECT_EQ(ChannelName(Channel::kVarVx), "var_vx");
  EXPECT_EQ(ChannelName(Channel::kVarVy), "var_vy");
  EXPECT_EQ(ChannelName(Channel::kCovVxy), "cov_vxy");
}

TEST(CountLabelsTest, CountsEveryClassAcrossBlockBoundaries) {
  for (std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{4095}, std::size_t{4096},
                        std::size_t{4097}, std::size_t{360000}}) {
    std::vector<uint8_t> labels(n);
    std::size_t is_static = 0, dynamic = 0;
    for (std::size_t i = 0; i < n; ++i) {
      labels[i] = static_cast<uint8_t>((i * 7 + i / 13) % 3);
      is_static += labels[i] == 1;
      dynamic += labels[i] == 2;
    }
    const LabelCounts counts = CountLabels(labels);
    EXPECT_EQ(counts.is_static, is_static) << n;
    EXPECT_EQ(counts.dynamic, dynamic) << n;
  }
  const std::vector<uint8_t> all_dynamic(10000, 2);  // a block of 4096 twos does not overflow
  EXPECT_EQ(CountLabels(all_dynamic).dynamic, 10000u);
  EXPECT_EQ(CountLabels(all_dynamic).is_static, 0u);
}

}  // namespace
}  // namespace dog
