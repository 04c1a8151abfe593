// Conversion between raw wire plane bytes and float32 values, for every wire dtype. No protobuf:
// the caller hands over the bytes and the dtype fields of a dog.v1.Plane.
#ifndef DOG_CORE_GRID_PLANE_CODEC_H_
#define DOG_CORE_GRID_PLANE_CODEC_H_

#include <array>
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
// Same, with the grid shape for the byte-count message, e.g. "grid.vel_x.data: expected 1440000
// bytes (600 x 600 FLOAT32), got 1439996" (the overload above says "(360000 cells FLOAT32)").
// `rows` x `cols` is only used in the message (out.size() is what counts). Both overloads are
// thread-safe and leave `out` untouched on failure (every check precedes the first write).
absl::Status DecodePlane(const WirePlaneView& plane, std::string_view field, int rows, int cols,
                         std::span<float> out);

// Cell `cell` of a plane that DecodePlane accepts (known dtype, enough bytes, valid UINT8 map;
// none of it re-checked here): the value DecodePlane writes there, bit for bit. NaN for an
// unknown dtype. Thread-safe.
float DecodeCell(const WirePlaneView& plane, std::size_t cell);

// Encodes `values` as dtype. FLOAT16 rounds to nearest even (overflow -> +-inf). UINT8 uses
// q = round((v - offset) / scale) clamped to [0, 255] (ties to even; NaN -> 0); `scale` and
// `offset` must be set by the caller (see Uint8RangeFor). Returns the raw little-endian bytes;
// empty for kUnspecified or unknown dtypes.
std::string EncodePlane(std::span<const float> values, PlaneDtype dtype, float scale = 1.0f,
                        float offset = 0.0f);
// The value DecodePlane gives each of the 256 bytes under `plane`'s UINT8 map (scale, offset),
// bit for bit; the map is not checked.
std::array<float, 256> Uint8ByteValues(const WirePlaneView& plane);

// Whether any cell i of two UINT8 planes has decoded(a[i]) + decoded(b[i]) > limit, each value
// decoded bit for bit as DecodePlane decodes it (over the shorter plane). Exact. With valid maps
// (scale > 0) it first bounds the byte sums of the failing pairs and reads the planes once as
// bytes; the vectorised float pass runs only when some cell's byte sum reaches that bound.
bool AnyUint8SumAbove(const WirePlaneView& a, const WirePlaneView& b, float limit);

// EncodePlane into `out`, which must hold exactly values.size() * DtypeSize(dtype) bytes (e.g.
// a region of shared memory). Returns false, writing nothing, when it does not.
bool EncodePlaneInto(std::span<const float> values, PlaneDtype dtype, float scale, float offset,
                     std::span<std::byte> out);

// Scale/offset mapping [lo, hi] onto [0, 255]: scale = (hi - lo) / 255, offset = lo. When the
// range is not usable (hi <= lo, non-finite bounds, or a width that over/underflows) the result
// is {scale 1, offset lo} ({1, 0} when lo is not finite), still a valid UINT8 map.
struct AffineMap {
  float scale = 1.0f;
  float offset = 0.0f;
};
AffineMap Uint8RangeFor(float lo, float hi);
// The UINT8 map of values in [0, 1] (probabilities): scale 1 / 255, offset 0.
inline constexpr AffineMap kUnitIntervalUint8{1.0f / 255.0f, 0.0f};

// A closed interval of float values.
struct ValueBounds {
  float lo = 0.0f;
  float hi = 0.0f;
};
// An interval holding every value DecodePlane writes for a UINT8 plane with this map: offset
// (q = 0) up to offset + 255 * scale, the upper end widened by a few float roundings so that it
// holds however the decoder rounds (fused or separate multiply-add). Requires a valid map
// (finite offset, finite scale > 0); hi is +inf when the range overflows.
ValueBounds Uint8DecodedBounds(float scale, float offset);

// IEEE 754 binary16 <-> binary32 (round to nearest even; NaN stays NaN).
uint16_t FloatToHalf(float value);
float HalfToFloat(uint16_t half);

}  // namespace dog

#endif  // DOG_CORE_GRID_PLANE_CODEC_H_
