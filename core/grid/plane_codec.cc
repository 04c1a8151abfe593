#include "core/grid/plane_codec.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "absl/strings/str_cat.h"
#include "core/grid/vector_clones.h"

namespace dog {
namespace {

constexpr bool kLittleEndian = std::endian::native == std::endian::little;

// Debian's abseil is built with its own absl::string_view (not std::string_view).
absl::string_view Sv(std::string_view s) { return absl::string_view(s.data(), s.size()); }

uint32_t FloatBits(float f) { return std::bit_cast<uint32_t>(f); }
float BitsFloat(uint32_t u) { return std::bit_cast<float>(u); }

// Little-endian loads/stores that compile to plain moves on little-endian hosts.
uint32_t LoadLe32(const unsigned char* p) {
  return uint32_t{p[0]} | uint32_t{p[1]} << 8 | uint32_t{p[2]} << 16 | uint32_t{p[3]} << 24;
}
uint16_t LoadLe16(const unsigned char* p) {
  return static_cast<uint16_t>(uint16_t{p[0]} | uint16_t{p[1]} << 8);
}

// Round-to-nearest-even binary32 -> binary16 (after F. Giesen's float_to_half_fast3_rtne),
// written branch-free (all three paths computed, one selected) so plane loops vectorise.
// Requires the default FP environment (round to nearest, no flush-to-zero): the subnormal path
// rounds through one float addition.
inline uint16_t FloatToHalfImpl(float value) {
  constexpr uint32_t kF32Infinity = 255u << 23;
  constexpr uint32_t kF16Overflow = (127u + 16u) << 23;  // 65536.0f: anything >= is inf/NaN
  constexpr uint32_t kF16MinNormal = 113u << 23;         // 2^-14
  // 0.5f: adding it aligns a value < 2^-14 so its bits 0..9 are the half mantissa, rounded.
  constexpr uint32_t kDenormMagic = ((127u - 15u) + (23u - 10u) + 1u) << 23;
  const uint32_t bits = FloatBits(value);
  const uint32_t sign = bits & 0x80000000u;
  const uint32_t x = bits ^ sign;
  // Inf/NaN/overflow: NaN keeps its top mantissa bits and is forced quiet; the rest give inf.
  const uint32_t special = x > kF32Infinity ? (0x7e00u | ((x >> 13) & 0x3ffu)) : 0x7c00u;
  // Below 2^-14: subnormal half or zero.
  const uint32_t subnormal = FloatBits(BitsFloat(x) + BitsFloat(kDenormMagic)) - kDenormMagic;
  // Normal: rebias the exponent, add the rounding bias plus the ties-to-even bit, truncate
  // (the unsigned wrap is intended; a carry into the exponent turns 65520.. into inf).
  const uint32_t normal = (x + ((15u - 127u) << 23) + 0xfffu + ((x >> 13) & 1u)) >> 13;
  const uint32_t h = x >= kF16Overflow ? special : x < kF16MinNormal ? subnormal : normal;
  return static_cast<uint16_t>(h | (sign >> 16));
}

// Exact binary16 -> binary32 (after F. Giesen's half_to_float_fast4), branch-free. NaN payloads
// are kept.
inline float HalfToFloatImpl(uint16_t half) {
  constexpr uint32_t kShiftedExp = 0x7c00u << 13;  // exponent mask after the shift
  constexpr uint32_t kMagic = 113u << 23;          // 2^-14 as float bits
  const uint32_t shifted = (uint32_t{half} & 0x7fffu) << 13;
  const uint32_t exp = shifted & kShiftedExp;
  const uint32_t rebiased = shifted + ((127u - 15u) << 23);
  const uint32_t special = rebiased + ((128u - 16u) << 23);  // inf/NaN: exponent 255
  // Zero/subnormal: renormalise through one exact float subtraction.
  const uint32_t subnormal = FloatBits(BitsFloat(rebiased + (1u << 23)) - BitsFloat(kMagic));
  const uint32_t o = exp == kShiftedExp ? special : exp == 0 ? subnormal : rebiased;
  return BitsFloat(o | ((uint32_t{half} & 0x8000u) << 16));
}

void DecodeFloat32(const unsigned char* src, std::span<float> out) {
  if constexpr (kLittleEndian) {
    if (!out.empty()) std::memcpy(out.data(), src, out.size() * sizeof(float));
  } else {
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = BitsFloat(LoadLe32(src + 4 * i));
  }
}

DOG_VECTOR_CLONES void DecodeFloat16(const unsigned char* __restrict src, std::size_t n,
                                     float* __restrict out) {
  for (std::size_t i = 0; i < n; ++i) out[i] = HalfToFloatImpl(LoadLe16(src + 2 * i));
}

// The UINT8 map, compiled as this target compiles it (-ffp-contract=off: no fused multiply-add),
// for the plane loop and for single cells alike.
inline float Uint8Value(unsigned char q, float scale, float offset) {
  return offset + scale * static_cast<float>(q);
}

DOG_VECTOR_CLONES void DecodeUint8(const unsigned char* __restrict src, std::size_t n, float scale,
                                   float offset, float* __restrict out) {
  for (std::size_t i = 0; i < n; ++i) out[i] = Uint8Value(src[i], scale, offset);
}

DOG_VECTOR_CLONES int AnyPairSumAbove(const unsigned char* __restrict a, float scale_a,
                                      float offset_a, const unsigned char* __restrict b,
                                      float scale_b, float offset_b, std::size_t n, float limit) {
  int any = 0;
  for (std::size_t i = 0; i < n; ++i) {
    any |= Uint8Value(a[i], scale_a, offset_a) + Uint8Value(b[i], scale_b, offset_b) > limit;
  }
  return any;
}

// max(a[i] + b[i]) over i < n, 0 for n == 0 (16-bit lanes: the sums fit, and signed ones keep
// the maximum one instruction on every x86 level).
DOG_VECTOR_CLONES int MaxByteSum(const unsigned char* __restrict a,
                                 const unsigned char* __restrict b, std::size_t n) {
  int16_t max_sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto sum = static_cast<int16_t>(a[i] + b[i]);
    max_sum = sum > max_sum ? sum : max_sum;
  }
  return max_sum;
}

DOG_VECTOR_CLONES void EncodeFloat16(const float* __restrict values, std::size_t n,
                                     unsigned char* __restrict dst) {
  for (std::size_t i = 0; i < n; ++i) {
    const uint16_t h = FloatToHalfImpl(values[i]);
    dst[2 * i] = static_cast<unsigned char>(h);
    dst[2 * i + 1] = static_cast<unsigned char>(h >> 8);
  }
}

DOG_VECTOR_CLONES void EncodeUint8(const float* __restrict values, std::size_t n, float scale,
                                   float offset, unsigned char* __restrict dst) {
  for (std::size_t i = 0; i < n; ++i) {
    // Clamp to [0, 255] as compare-selects (vectorisable, unlike std::fmin/fmax); NaN -> 0.
    // The clamp also keeps the rounding trick below in its range.
    const float x = (values[i] - offset) / scale;
    const float above = x > 0.0f ? x : 0.0f;
    const float q = above < 255.0f ? above : 255.0f;
    // q + 2^23 has no fraction bits left: its low mantissa byte is round-half-even(q).
    dst[i] = static_cast<unsigned char>(FloatBits(q + 0x1p23f) & 0xffu);
  }
}

std::string DtypeLabel(PlaneDtype dtype) {
  const std::string_view name = DtypeName(dtype);
  if (name == "UNKNOWN") return absl::StrCat("unknown dtype ", static_cast<int>(dtype));
  return std::string(name);
}

}  // namespace

std::size_t DtypeSize(PlaneDtype dtype) {
  switch (dtype) {
    case PlaneDtype::kFloat32:
      return 4;
    case PlaneDtype::kFloat16:
      return 2;
    case PlaneDtype::kUint8:
      return 1;
    case PlaneDtype::kUnspecified:
      return 0;
  }
  return 0;
}

std::string_view DtypeName(PlaneDtype dtype) {
  switch (dtype) {
    case PlaneDtype::kFloat32:
      return "FLOAT32";
    case PlaneDtype::kFloat16:
      return "FLOAT16";
    case PlaneDtype::kUint8:
      return "UINT8";
    case PlaneDtype::kUnspecified:
      return "UNSPECIFIED";
  }
  return "UNKNOWN";
}

uint16_t FloatToHalf(float value) { return FloatToHalfImpl(value); }

float HalfToFloat(uint16_t half) { return HalfToFloatImpl(half); }

AffineMap Uint8RangeFor(float lo, float hi) {
  if (!std::isfinite(lo)) return AffineMap{1.0f, 0.0f};
  if (!(hi > lo) || !std::isfinite(hi)) return AffineMap{1.0f, lo};
  const float scale = (hi - lo) / 255.0f;
  if (!std::isfinite(scale) || !(scale > 0.0f)) return AffineMap{1.0f, lo};
  return AffineMap{scale, lo};
}

ValueBounds Uint8DecodedBounds(float scale, float offset) {
  // q = 0 decodes to offset exactly either way, and decoding is monotonic in q. At q = 255 a
  // float decoder errs by at most half an ulp of the product plus half an ulp of the sum; the
  // margin (computed in double, where the exact value is held to 1e-16) is several of each.
  const double product = static_cast<double>(scale) * 255.0;
  const double exact = static_cast<double>(offset) + product;
  const double margin = 0x1p-21 * (std::abs(product) + std::abs(exact));
  const float inf = std::numeric_limits<float>::infinity();
  return ValueBounds{.lo = offset, .hi = std::nextafter(static_cast<float>(exact + margin), inf)};
}

absl::Status DecodePlane(const WirePlaneView& plane, std::string_view field, std::span<float> out) {
  return DecodePlane(plane, field, /*rows=*/-1, /*cols=*/-1, out);
}

absl::Status DecodePlane(const WirePlaneView& plane, std::string_view field, int rows, int cols,
                         std::span<float> out) {
  const std::size_t element = DtypeSize(plane.dtype);
  if (element == 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        Sv(field), ".dtype: expected FLOAT32, FLOAT16 or UINT8, got ", DtypeLabel(plane.dtype)));
  }
  const std::size_t expected = out.size() * element;
  if (plane.data.size() != expected) {
    const std::string shape = rows >= 0 && cols >= 0 ? absl::StrCat(rows, " x ", cols)
                                                     : absl::StrCat(out.size(), " cells");
    return absl::InvalidArgumentError(
        absl::StrCat(Sv(field), ".data: expected ", expected, " bytes (", shape, " ",
                     Sv(DtypeName(plane.dtype)), "), got ", plane.data.size()));
  }
  const auto* src = reinterpret_cast<const unsigned char*>(plane.data.data());
  switch (plane.dtype) {
    case PlaneDtype::kFloat32:
      DecodeFloat32(src, out);
      break;
    case PlaneDtype::kFloat16:
      DecodeFloat16(src, out.size(), out.data());
      break;
    case PlaneDtype::kUint8:
      if (!std::isfinite(plane.scale) || !(plane.scale > 0.0f)) {
        return absl::InvalidArgumentError(absl::StrCat(
            Sv(field), ".scale: expected a finite value > 0 for UINT8, got ", plane.scale));
      }
      if (!std::isfinite(plane.offset)) {
        return absl::InvalidArgumentError(absl::StrCat(
            Sv(field), ".offset: expected a finite value for UINT8, got ", plane.offset));
      }
      DecodeUint8(src, out.size(), plane.scale, plane.offset, out.data());
      break;
    case PlaneDtype::kUnspecified:
      break;  // rejected above
  }
  return absl::OkStatus();
}

float DecodeCell(const WirePlaneView& plane, std::size_t cell) {
  const auto* src = reinterpret_cast<const unsigned char*>(plane.data.data());
  switch (plane.dtype) {
    case PlaneDtype::kFloat32:
      return BitsFloat(LoadLe32(src + 4 * cell));
    case PlaneDtype::kFloat16:
      return HalfToFloatImpl(LoadLe16(src + 2 * cell));
    case PlaneDtype::kUint8:
      return Uint8Value(src[cell], plane.scale, plane.offset);
    case PlaneDtype::kUnspecified:
      break;
  }
  return std::numeric_limits<float>::quiet_NaN();
}

bool EncodePlaneInto(std::span<const float> values, PlaneDtype dtype, float scale, float offset,
                     std::span<std::byte> out) {
  if (out.size() != values.size() * DtypeSize(dtype)) return false;
  auto* dst = reinterpret_cast<unsigned char*>(out.data());
  switch (dtype) {
    case PlaneDtype::kFloat32:
      if constexpr (kLittleEndian) {
        if (!values.empty()) std::memcpy(dst, values.data(), out.size());
      } else {
        for (std::size_t i = 0; i < values.size(); ++i) {
          const uint32_t u = FloatBits(values[i]);
          for (int b = 0; b < 4; ++b) dst[4 * i + b] = static_cast<unsigned char>(u >> (8 * b));
        }
      }
      break;
    case PlaneDtype::kFloat16:
      EncodeFloat16(values.data(), values.size(), dst);
      break;
    case PlaneDtype::kUint8:
      EncodeUint8(values.data(), values.size(), scale, offset, dst);
      break;
    case PlaneDtype::kUnspecified:
      break;  // DtypeSize 0: nothing to write
  }
  return true;
}

std::array<float, 256> Uint8ByteValues(const WirePlaneView& plane) {
  std::array<float, 256> values;
  for (int q = 0; q < 256; ++q) {
    values[q] = Uint8Value(static_cast<unsigned char>(q), plane.scale, plane.offset);
  }
  return values;
}

bool AnyUint8SumAbove(const WirePlaneView& a, const WirePlaneView& b, float limit) {
  const std::size_t n = std::min(a.data.size(), b.data.size());
  const auto* qa = reinterpret_cast<const unsigned char*>(a.data.data());
  const auto* qb = reinterpret_cast<const unsigned char*>(b.data.data());
  auto exact = [&] {
    return AnyPairSumAbove(qa, a.scale, a.offset, qb, b.scale, b.offset, n, limit) != 0;
  };
  const auto increasing = [](const WirePlaneView& p) {
    return std::isfinite(p.scale) && p.scale > 0.0f && std::isfinite(p.offset);
  };
  if (!increasing(a) || !increasing(b)) return exact();
  // With both maps increasing, decoded(a) + decoded(b) is non-decreasing in either byte (IEEE
  // rounding is monotone), so for each byte x of `a` the bytes y of `b` whose sum exceeds the
  // limit are y >= first_above(x). Every such pair has x + y >= min_sum, the smallest x +
  // first_above(x): when no cell's byte sum reaches it, no cell exceeds the limit, and a byte-wide
  // maximum, a quarter of the float pass's work, says so. Otherwise the float pass decides.
  const std::array<float, 256> a_values = Uint8ByteValues(a);
  const std::array<float, 256> b_values = Uint8ByteValues(b);
  int min_sum = 2 * 255 + 1;
  for (int x = 0; x < 256; ++x) {
    const float* first_above =
        std::partition_point(b_values.begin(), b_values.end(),
                             [&](float b_value) { return !(a_values[x] + b_value > limit); });
    min_sum = std::min(min_sum, x + static_cast<int>(first_above - b_values.begin()));
  }
  if (min_sum > 2 * 255) return false;
  if (MaxByteSum(qa, qb, n) < min_sum) return false;
  return exact();
}

std::string EncodePlane(std::span<const float> values, PlaneDtype dtype, float scale,
                        float offset) {
  std::string bytes(values.size() * DtypeSize(dtype), '\0');
  EncodePlaneInto(values, dtype, scale, offset,
                  std::as_writable_bytes(std::span<char>(bytes.data(), bytes.size())));
  return bytes;
}

}  // namespace dog
