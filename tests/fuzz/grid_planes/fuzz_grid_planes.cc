// Fuzz target for the untrusted-input path of core/grid: wire plane bytes -> DecodePlane ->
// ValidateGrid -> derived quantities and encodings. Must never crash, and checks invariants that
// hold for every input (a violation traps, so the fuzzer reports it).
//
// Input layout (little-endian):
//   byte 0: rows - 1 (1..256)        byte 1: cols - 1 (1..256)
//   byte 2: dtype (any value; 0 and > 3 must be rejected cleanly)
//   byte 3: flags: bits 0-2 encoding combination (0, 6, 7 invalid), bit 3 8-bit discretisation,
//           bit 4 use the exact byte count for every plane (else planes take what is left)
//   bytes 4-7: UINT8 scale (float32)   bytes 8-11: UINT8 offset (float32)
//   bytes 12-15: encoding range t (float32)
//   rest: payload, consumed plane by plane in channel order.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "core/grid/derived.h"
#include "core/grid/encoding.h"
#include "core/grid/grid.h"
#include "core/grid/plane_codec.h"
#include "core/grid/validate.h"

namespace {

float LoadFloat(const uint8_t* p) {
  uint32_t u = uint32_t{p[0]} | uint32_t{p[1]} << 8 | uint32_t{p[2]} << 16 | uint32_t{p[3]} << 24;
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

void Check(bool condition) {
  if (!condition) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  constexpr size_t kHeader = 16;
  if (size < kHeader) return 0;
  const int rows = 1 + data[0];
  const int cols = 1 + data[1];
  const auto dtype = static_cast<dog::PlaneDtype>(data[2]);
  const uint8_t flags = data[3];
  const float scale = LoadFloat(data + 4);
  const float offset = LoadFloat(data + 8);
  const float range_t = LoadFloat(data + 12);
  std::string_view payload(reinterpret_cast<const char*>(data + kHeader), size - kHeader);

  absl::StatusOr<dog::Grid> created =
      dog::Grid::Create(dog::GridGeometry{.rows = rows, .cols = cols, .cell_size_m = 0.15f});
  Check(created.ok());
  dog::Grid grid = *std::move(created);
  const size_t cells = grid.cell_count();
  const size_t plane_bytes = cells * dog::DtypeSize(dtype);

  bool all_decoded = true;
  dog::KnownBounds known;  // what GridFromProto tells validation about UINT8 planes
  std::vector<dog::WirePlaneView> mass_views;  // m(O), m(F) as decoded
  for (int c = 0; c < dog::kNumChannels; ++c) {
    const auto channel = static_cast<dog::Channel>(c);
    size_t take = payload.size();
    if (flags & 0x10) take = std::min(take, plane_bytes);
    const dog::WirePlaneView view{
        .dtype = dtype, .data = payload.substr(0, take), .scale = scale, .offset = offset};
    payload.remove_prefix(take);
    std::vector<float> before(grid.plane(channel).begin(), grid.plane(channel).end());
    const absl::Status status =
        dog::DecodePlane(view, "grid.plane", rows, cols, grid.plane(channel));
    if (!status.ok()) {
      Check(status.code() == absl::StatusCode::kInvalidArgument);
      Check(!status.message().empty());
      // Failure leaves the output untouched.
      Check(std::memcmp(before.data(), grid.plane(channel).data(), cells * sizeof(float)) == 0);
      all_decoded = false;
      continue;
    }
    Check(view.data.size() == plane_bytes);
    if (channel == dog::Channel::kOccMass || channel == dog::Channel::kFreeMass) {
      mass_views.push_back(view);
    }
    if (dtype == dog::PlaneDtype::kUint8) {
      // Every decoded value lies within the bounds validation may rely on.
      const dog::ValueBounds bounds = dog::Uint8DecodedBounds(scale, offset);
      for (float v : grid.plane(channel)) Check(v >= bounds.lo && v <= bounds.hi);
      known[c] = bounds;
    }
    // Re-encoding reproduces the bytes for the float dtypes (NaN halfs excepted).
    if (dtype == dog::PlaneDtype::kFloat32) {
      Check(dog::EncodePlane(grid.plane(channel), dtype) == view.data);
    } else if (dtype == dog::PlaneDtype::kFloat16) {
      const std::string again = dog::EncodePlane(grid.plane(channel), dtype);
      for (size_t i = 0; i < cells; ++i) {
        if (!std::isnan(grid.plane(channel)[i])) {
          Check(std::memcmp(again.data() + 2 * i, view.data.data() + 2 * i, 2) == 0);
        }
      }
    }
  }

  const absl::Status valid = dog::ValidateGrid(grid);
  // Skipping the scans the UINT8 bounds prove changes nothing, message included.
  const absl::Status with_known = dog::ValidateGrid(grid, {}, "grid.", known);
  Check(with_known.code() == valid.code() && with_known.message() == valid.message());
  // The mass sum checked on two UINT8 planes' bytes decides and words it as on their floats
  // (GridFromProto runs it after the other checks passed, for grids a cuda model keeps in wire
  // form).
  if (dtype == dog::PlaneDtype::kUint8 && mass_views.size() == 2 &&
      dog::ValidateGrid(grid, {}, "grid.", known, dog::MassSum::kChecked).ok()) {
    const absl::Status on_bytes =
        dog::CheckUint8MassSum(mass_views[0], mass_views[1], cols, {}, "grid.");
    Check(on_bytes.code() == valid.code() && on_bytes.message() == valid.message());
  }
  if (!valid.ok()) {
    Check(valid.code() == absl::StatusCode::kInvalidArgument);
    return 0;
  }
  if (!all_decoded) return 0;

  std::vector<float> derived(cells);
  dog::ComputePignisticOccupancy(grid, derived);
  dog::ComputeMahalanobisDistance(grid, derived);
  for (float m : derived) Check(m >= 0.0f && std::isfinite(m));

  const dog::InputEncoding encoding{
      .combination = flags & 0x7, .range_t = range_t, .discretize_8bit = (flags & 0x8) != 0};
  std::vector<float> input(dog::kEncodedChannels * cells);
  const absl::Status encoded = dog::EncodeInput(grid, encoding, input);
  Check(encoded.ok() == dog::CheckEncoding(encoding).ok());
  if (encoded.ok()) {
    for (float v : input) Check(v >= 0.0f && v <= 1.0f);
  }
  return 0;
}
