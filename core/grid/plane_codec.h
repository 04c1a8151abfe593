// Conversion between raw wire plane bytes and float32 values, for every wire dtype. No protobuf:
// the caller hands over the bytes and the dtype fields of a dog.v1.Plane.
#ifndef DOG_CORE_GRID_PLANE_CODEC_H_
#define DOG_CORE_GRID_PLANE_CODEC_H_

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace dog {

// Numerically identical to dog.v1.PlaneDtype.
enum class PlaneDtype : int {
  kUnspecified = 0,
  kFloat32 = 1,
  kFloat16 = 2,
  kUint8 = 3,
};

// Bytes per element of dtype; 0 for kUnspecified or unknown values.
std::size_t DtypeSize(PlaneDtype dtype);
std::string_view DtypeName(PlaneDtype dtype);  // "FLOAT32", "FLOAT16", "UINT8", "UNSPECIFIED"

// A plane as it travels: raw little-endian bytes, dtype, and the UINT8 affine map
// value = offset + scale * q.
struct WirePlaneView {
  PlaneDtype dtype = PlaneDtype::kUnspecified;
  std::string_view data;
  float scale = 0.0f;
  float offset = 0.0f;
};

// Decodes `plane` into `out` (out.size() cells expected). `field` names the plane in errors, e.g.
// "grid.vel_x". INVALID_ARGUMENT when the dtype is unspecified or unknown, the byte count is not
// out.size() * DtypeSize(dtype), or (UINT8) scale is not finite and > 0 or offset not finite.
// Does not check the decoded values (see ValidateGrid).
absl::Status DecodePlane(const WirePlaneView& plane, std::string_view field, std::span<float> out);

// Encodes `values` as dtype. FLOAT16 rounds to nearest even (overflow -> +-inf). UINT8 uses
// q = round((v - offset) / scale) clamped to [0, 255]; `scale` and `offset` must be set by the
// caller (see Uint8RangeFor). Returns the raw bytes.
std::string EncodePlane(std::span<const float> values, PlaneDtype dtype, float scale = 1.0f,
                        float offset = 0.0f);

// Scale/offset mapping [lo, hi] onto [0, 255] (hi > lo).
struct AffineMap {
  float scale = 1.0f;
  float offset = 0.0f;
};
AffineMap Uint8RangeFor(float lo, float hi);

// IEEE 754 binary16 <-> binary32 (round to nearest even; NaN stays NaN).
uint16_t FloatToHalf(float value);
float HalfToFloat(uint16_t half);

}  // namespace dog

#endif  // DOG_CORE_GRID_PLANE_CODEC_H_
