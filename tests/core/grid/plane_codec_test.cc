#include "core/grid/plane_codec.h"

#include <bit>
#include <cfloat>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dog {
namespace {

using ::testing::HasSubstr;

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

std::string Message(const absl::Status& status) { return std::string(status.message()); }

// Reference value of a binary16 pattern, from its definition.
double HalfReference(uint16_t h) {
  const int sign = (h & 0x8000) ? -1 : 1;
  const int exp = (h >> 10) & 0x1f;
  const int mant = h & 0x3ff;
  if (exp == 0) return sign * std::ldexp(mant, -24);
  if (exp == 31) return mant == 0 ? sign * std::numeric_limits<double>::infinity() : NAN;
  return sign * std::ldexp(1024 + mant, exp - 25);
}

TEST(Dtype, SizesAndNames) {
  EXPECT_EQ(DtypeSize(PlaneDtype::kFloat32), 4u);
  EXPECT_EQ(DtypeSize(PlaneDtype::kFloat16), 2u);
  EXPECT_EQ(DtypeSize(PlaneDtype::kUint8), 1u);
  EXPECT_EQ(DtypeSize(PlaneDtype::kUnspecified), 0u);
  EXPECT_EQ(DtypeSize(static_cast<PlaneDtype>(9)), 0u);
  EXPECT_EQ(DtypeName(PlaneDtype::kFloat32), "FLOAT32");
  EXPECT_EQ(DtypeName(PlaneDtype::kFloat16), "FLOAT16");
  EXPECT_EQ(DtypeName(PlaneDtype::kUint8), "UINT8");
  EXPECT_EQ(DtypeName(PlaneDtype::kUnspecified), "UNSPECIFIED");
}

TEST(Half, KnownPatternsToFloat) {
  EXPECT_EQ(HalfToFloat(0x0000), 0.0f);
  EXPECT_TRUE(std::signbit(HalfToFloat(0x8000)));
  EXPECT_EQ(HalfToFloat(0x8000), 0.0f);
  EXPECT_EQ(HalfToFloat(0x3c00), 1.0f);
  EXPECT_EQ(HalfToFloat(0xc000), -2.0f);
  EXPECT_EQ(HalfToFloat(0x3555), 0.333251953125f);
  EXPECT_EQ(HalfToFloat(0x3bff), 0.99951171875f);
  EXPECT_EQ(HalfToFloat(0x3c01), 1.0009765625f);
  EXPECT_EQ(HalfToFloat(0x7bff), 65504.0f);
  EXPECT_EQ(HalfToFloat(0xfbff), -65504.0f);
  EXPECT_EQ(HalfToFloat(0x0400), 0x1p-14f);         // smallest normal
  EXPECT_EQ(HalfToFloat(0x0001), 0x1p-24f);         // smallest subnormal
  EXPECT_EQ(HalfToFloat(0x03ff), 1023 * 0x1p-24f);  // largest subnormal
  EXPECT_EQ(HalfToFloat(0x8001), -0x1p-24f);
  EXPECT_EQ(HalfToFloat(0x7c00), kInf);
  EXPECT_EQ(HalfToFloat(0xfc00), -kInf);
  EXPECT_TRUE(std::isnan(HalfToFloat(0x7e00)));
  EXPECT_TRUE(std::isnan(HalfToFloat(0x7c01)));  // signalling pattern
  EXPECT_TRUE(std::isnan(HalfToFloat(0xfe00)));
}

TEST(Half, EveryPatternDecodesToItsDefinition) {
  for (uint32_t h = 0; h <= 0xffff; ++h) {
    const float got = HalfToFloat(static_cast<uint16_t>(h));
    const double want = HalfReference(static_cast<uint16_t>(h));
    if (std::isnan(want)) {
      ASSERT_TRUE(std::isnan(got)) << std::hex << h;
    } else {
      ASSERT_EQ(static_cast<double>(got), want) << std::hex << h;
      ASSERT_EQ(std::signbit(got), (h & 0x8000) != 0) << std::hex << h;
    }
  }
}

TEST(Half, EveryNonNanPatternRoundTripsBitExactly) {
  for (uint32_t h = 0; h <= 0xffff; ++h) {
    const bool is_nan = (h & 0x7c00) == 0x7c00 && (h & 0x3ff) != 0;
    const uint16_t back = FloatToHalf(HalfToFloat(static_cast<uint16_t>(h)));
    if (is_nan) {
      ASSERT_EQ(back & 0x7c00, 0x7c00) << std::hex << h;
      ASSERT_NE(back & 0x3ff, 0) << std::hex << h;
      ASSERT_EQ(back & 0x8000, h & 0x8000) << std::hex << h;
    } else {
      ASSERT_EQ(back, h) << std::hex << h;
    }
  }
}

TEST(Half, KnownFloatsToPatterns) {
  EXPECT_EQ(FloatToHalf(0.0f), 0x0000);
  EXPECT_EQ(FloatToHalf(-0.0f), 0x8000);
  EXPECT_EQ(FloatToHalf(1.0f), 0x3c00);
  EXPECT_EQ(FloatToHalf(-2.0f), 0xc000);
  EXPECT_EQ(FloatToHalf(1.0f / 3.0f), 0x3555);
  EXPECT_EQ(FloatToHalf(65504.0f), 0x7bff);
  EXPECT_EQ(FloatToHalf(0x1p-14f), 0x0400);
  EXPECT_EQ(FloatToHalf(0x1p-24f), 0x0001);
  EXPECT_EQ(FloatToHalf(kInf), 0x7c00);
  EXPECT_EQ(FloatToHalf(-kInf), 0xfc00);
  EXPECT_EQ(FloatToHalf(1e10f), 0x7c00);  // overflow -> inf
  EXPECT_EQ(FloatToHalf(-1e10f), 0xfc00);
  EXPECT_EQ(FloatToHalf(std::numeric_limits<float>::denorm_min()), 0x0000);  // underflow -> 0
  EXPECT_EQ(FloatToHalf(-1e-30f), 0x8000);
}

TEST(Half, NanStaysNan) {
  for (float nan :
       {kNaN, -kNaN, std::bit_cast<float>(0x7f800001u), std::bit_cast<float>(0xffc00001u)}) {
    const uint16_t h = FloatToHalf(nan);
    EXPECT_EQ(h & 0x7c00, 0x7c00);
    EXPECT_NE(h & 0x3ff, 0);
    EXPECT_TRUE(std::isnan(HalfToFloat(h)));
    EXPECT_EQ((h & 0x8000) != 0, std::signbit(nan));
  }
}

TEST(Half, RoundsToNearestEven) {
  // Halfway between 1 (0x3c00, even) and 1 + 2^-10 (0x3c01): to even.
  EXPECT_EQ(FloatToHalf(1.0f + 0x1p-11f), 0x3c00);
  // Halfway between 0x3c01 (odd) and 0x3c02 (even): to even (up).
  EXPECT_EQ(FloatToHalf(1.0f + 3 * 0x1p-11f), 0x3c02);
  // Just above / below the halfway point.
  EXPECT_EQ(FloatToHalf(std::nextafter(1.0f + 0x1p-11f, 2.0f)), 0x3c01);
  EXPECT_EQ(FloatToHalf(std::nextafter(1.0f + 3 * 0x1p-11f, 0.0f)), 0x3c01);
  // 65520 is halfway between 65504 (odd mantissa) and 65536 (= inf): to inf.
  EXPECT_EQ(FloatToHalf(65520.0f), 0x7c00);
  EXPECT_EQ(FloatToHalf(std::nextafter(65520.0f, 0.0f)), 0x7bff);
  // Subnormals: 2^-25 is halfway between 0 and 2^-24 -> 0; 3 * 2^-25 -> 2 * 2^-24.
  EXPECT_EQ(FloatToHalf(0x1p-25f), 0x0000);
  EXPECT_EQ(FloatToHalf(std::nextafter(0x1p-25f, 1.0f)), 0x0001);
  EXPECT_EQ(FloatToHalf(3 * 0x1p-25f), 0x0002);
  EXPECT_EQ(FloatToHalf(5 * 0x1p-25f), 0x0002);
  // Halfway between the largest subnormal (0x03ff, odd) and the smallest normal: up.
  EXPECT_EQ(FloatToHalf(0x1p-14f - 0x1p-25f), 0x0400);
  EXPECT_EQ(FloatToHalf(-(0x1p-14f - 0x1p-25f)), 0x8400);
}

// Property: for random finite floats in the half range the result is the nearest half, ties to
// the even pattern.
TEST(Half, RandomFloatsRoundToNearest) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> exponent(-27.0f, 16.0f);
  std::uniform_real_distribution<float> mantissa(1.0f, 2.0f);
  for (int i = 0; i < 200000; ++i) {
    float f = std::ldexp(mantissa(rng), static_cast<int>(exponent(rng)));
    if (i % 2) f = -f;
    if (std::fabs(f) >= 65520.0f) continue;
    const uint16_t h = FloatToHalf(f);
    const double got = HalfToFloat(h);
    const double err = std::fabs(got - f);
    const uint16_t up = static_cast<uint16_t>(h + 1);
    const uint16_t down = static_cast<uint16_t>(h - 1);
    for (uint16_t other : {up, down}) {
      if ((other & 0x7fff) > 0x7bff || ((other ^ h) & 0x8000)) continue;  // leaves range or sign
      const double other_err = std::fabs(HalfToFloat(other) - static_cast<double>(f));
      ASSERT_LE(err, other_err) << f;
      if (err == other_err) {
        ASSERT_EQ(h & 1, 0) << f;
      }
    }
  }
}

#if defined(__FLT16_MAX__)
// Independent oracle: the compiler's own binary16 conversion (correctly rounded).
TEST(Half, AgreesWithCompilerFloat16) {
  std::mt19937 rng(11);
  for (int i = 0; i < 200000; ++i) {
    const uint32_t bits = static_cast<uint32_t>(rng());
    const float f = std::bit_cast<float>(bits);
    if (std::isnan(f)) continue;
    const _Float16 h = static_cast<_Float16>(f);
    ASSERT_EQ(FloatToHalf(f), std::bit_cast<uint16_t>(h)) << f;
  }
}
#endif

WirePlaneView View(PlaneDtype dtype, const std::string& data, float scale = 0.0f,
                   float offset = 0.0f) {
  return WirePlaneView{.dtype = dtype, .data = data, .scale = scale, .offset = offset};
}

TEST(DecodePlane, Float32IsBitExact) {
  const std::vector<float> values = {0.0f, -0.0f, 1.5f, -3.25e-20f, 1e30f, 0x1p-149f, kInf};
  const std::string bytes = EncodePlane(values, PlaneDtype::kFloat32);
  ASSERT_EQ(bytes.size(), values.size() * 4);
  // Little-endian on the wire: 1.5f = 0x3fc00000.
  EXPECT_EQ(static_cast<unsigned char>(bytes[8]), 0x00);
  EXPECT_EQ(static_cast<unsigned char>(bytes[10]), 0xc0);
  EXPECT_EQ(static_cast<unsigned char>(bytes[11]), 0x3f);
  std::vector<float> out(values.size());
  ASSERT_TRUE(DecodePlane(View(PlaneDtype::kFloat32, bytes), "grid.vel_x", out).ok());
  for (std::size_t i = 0; i < values.size(); ++i) {
    EXPECT_EQ(std::bit_cast<uint32_t>(out[i]), std::bit_cast<uint32_t>(values[i])) << i;
  }
}

TEST(DecodePlane, Float16LittleEndianBytes) {
  const std::string bytes("\x00\x3c\x00\xc0\xff\x7b\x01\x00", 8);
  std::vector<float> out(4);
  ASSERT_TRUE(DecodePlane(View(PlaneDtype::kFloat16, bytes), "grid.occ_mass", out).ok());
  EXPECT_EQ(out[0], 1.0f);
  EXPECT_EQ(out[1], -2.0f);
  EXPECT_EQ(out[2], 65504.0f);
  EXPECT_EQ(out[3], 0x1p-24f);
}

// Round trip error bound for FLOAT16: |x - x'| <= 2^-11 |x| for normal halfs, <= 2^-25 in the
// subnormal range.
TEST(DecodePlane, Float16RoundTripWithinHalfUlp) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> dist(-60000.0f, 60000.0f);
  std::vector<float> values(5000);
  for (std::size_t i = 0; i < values.size(); ++i) {
    values[i] = dist(rng) * (i % 3 == 0 ? 1e-8f : i % 3 == 1 ? 1e-3f : 1.0f);
  }
  const std::string bytes = EncodePlane(values, PlaneDtype::kFloat16);
  ASSERT_EQ(bytes.size(), values.size() * 2);
  std::vector<float> out(values.size());
  ASSERT_TRUE(DecodePlane(View(PlaneDtype::kFloat16, bytes), "f", out).ok());
  for (std::size_t i = 0; i < values.size(); ++i) {
    const float bound = std::max(std::fabs(values[i]) * 0x1p-11f, 0x1p-25f);
    ASSERT_LE(std::fabs(out[i] - values[i]), bound) << values[i];
  }
}

TEST(DecodePlane, Uint8Affine) {
  const std::string bytes("\x00\x01\x14\xff", 4);
  std::vector<float> out(4);
  ASSERT_TRUE(DecodePlane(View(PlaneDtype::kUint8, bytes, 0.5f, -10.0f), "g", out).ok());
  EXPECT_EQ(out[0], -10.0f);
  EXPECT_EQ(out[1], -9.5f);
  EXPECT_EQ(out[2], 0.0f);
  EXPECT_EQ(out[3], 117.5f);
  EXPECT_EQ(EncodePlane(out, PlaneDtype::kUint8, 0.5f, -10.0f), bytes);
}

TEST(EncodePlane, Uint8ClampsRoundsHalfToEvenAndSendsNanToZero) {
  const std::vector<float> values = {-100.0f, 1000.0f, kNaN, -kInf, kInf, 1.0f, 1.5f, 2.5f, 3.5f};
  // scale 1, offset 0: q = round(v).
  const std::string bytes = EncodePlane(values, PlaneDtype::kUint8, 1.0f, 0.0f);
  const std::vector<unsigned char> want = {0, 255, 0, 0, 255, 1, 2, 2, 4};
  ASSERT_EQ(bytes.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(static_cast<unsigned char>(bytes[i]), want[i]) << values[i];
  }
}

// Round trip error bound for UINT8 on [lo, hi]: |x - x'| <= scale / 2 (+ float rounding).
TEST(EncodePlane, Uint8RoundTripWithinHalfStep) {
  const AffineMap map = Uint8RangeFor(-10.0f, 10.0f);
  std::vector<float> values;
  for (int i = 0; i <= 2000; ++i) values.push_back(-10.0f + 0.01f * i);
  const std::string bytes = EncodePlane(values, PlaneDtype::kUint8, map.scale, map.offset);
  std::vector<float> out(values.size());
  ASSERT_TRUE(DecodePlane(View(PlaneDtype::kUint8, bytes, map.scale, map.offset), "g", out).ok());
  for (std::size_t i = 0; i < values.size(); ++i) {
    ASSERT_LE(std::fabs(out[i] - values[i]), map.scale * 0.5f + 1e-5f) << values[i];
  }
  EXPECT_EQ(out.front(), -10.0f);
  EXPECT_NEAR(out.back(), 10.0f, 1e-5f);
}

TEST(Uint8RangeFor, MapsRangeOntoByte) {
  const AffineMap map = Uint8RangeFor(-10.0f, 10.0f);
  EXPECT_FLOAT_EQ(map.scale, 20.0f / 255.0f);
  EXPECT_EQ(map.offset, -10.0f);
  const AffineMap unit = Uint8RangeFor(0.0f, 1.0f);
  EXPECT_FLOAT_EQ(unit.scale, 1.0f / 255.0f);
  EXPECT_EQ(unit.offset, 0.0f);
}

TEST(Uint8RangeFor, DegenerateRangesGiveAValidMap) {
  for (auto [lo, hi] : {std::pair{1.0f, 1.0f}, std::pair{2.0f, 1.0f}, std::pair{0.0f, kInf},
                        std::pair{0.0f, kNaN}, std::pair{-3e38f, 3e38f}}) {
    const AffineMap map = Uint8RangeFor(lo, hi);
    EXPECT_TRUE(std::isfinite(map.scale) && map.scale > 0.0f) << lo << " " << hi;
    EXPECT_EQ(map.offset, lo);
  }
  const AffineMap nan_lo = Uint8RangeFor(kNaN, 1.0f);
  EXPECT_EQ(nan_lo.scale, 1.0f);
  EXPECT_EQ(nan_lo.offset, 0.0f);
}

// Validation skips the per-cell range checks of UINT8 planes on the strength of these bounds, so
// they must hold every decoded value: every byte, over maps with cancelling and huge ranges.
TEST(Uint8DecodedBounds, HoldEveryDecodedValue) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> exponent(-30.0f, 30.0f);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  std::string bytes(256, '\0');
  for (int q = 0; q < 256; ++q) bytes[q] = static_cast<char>(q);
  std::vector<float> decoded(256);
  int checked = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const float scale = std::abs(unit(rng)) * std::exp2(exponent(rng)) + 1e-30f;
    // Offsets near -255 * scale make the upper end cancel towards 0.
    const float offset = trial % 2 == 0 ? unit(rng) * std::exp2(exponent(rng))
                                        : -255.0f * scale * (1.0f + unit(rng) * 1e-6f);
    if (!std::isfinite(offset) || !std::isfinite(scale) || !(scale > 0.0f)) continue;
    const WirePlaneView view{
        .dtype = PlaneDtype::kUint8, .data = bytes, .scale = scale, .offset = offset};
    ASSERT_TRUE(DecodePlane(view, "p", decoded).ok());
    const ValueBounds bounds = Uint8DecodedBounds(scale, offset);
    for (int q = 0; q < 256; ++q) {
      ASSERT_GE(decoded[q], bounds.lo) << "scale " << scale << " offset " << offset << " q " << q;
      ASSERT_LE(decoded[q], bounds.hi) << "scale " << scale << " offset " << offset << " q " << q;
    }
    ++checked;
  }
  EXPECT_GT(checked, 19000);
  // The unit map the server and clients use for masses stays within validation's mass tolerance.
  const AffineMap unit_map = Uint8RangeFor(0.0f, 1.0f);
  const ValueBounds mass = Uint8DecodedBounds(unit_map.scale, unit_map.offset);
  EXPECT_EQ(mass.lo, 0.0f);
  EXPECT_LT(mass.hi, 1.0001f);
  EXPECT_EQ(Uint8DecodedBounds(FLT_MAX, 0.0f).hi, std::numeric_limits<float>::infinity());
}

// One cell at a time reads what the plane decoder writes, bit for bit, for every dtype (UINT8
// with maps whose products round, FLOAT16 over every pattern, FLOAT32 with NaN payloads).
TEST(DecodeCell, EqualsThePlaneDecoderBitForBit) {
  std::mt19937 rng(11);
  std::vector<WirePlaneView> planes;
  std::string u8(256, '\0'), f16(2 * 65536, '\0'), f32(4 * 1000, '\0');
  for (int q = 0; q < 256; ++q) u8[q] = static_cast<char>(q);
  for (int h = 0; h < 65536; ++h) {
    f16[2 * h] = static_cast<char>(h & 0xff);
    f16[2 * h + 1] = static_cast<char>(h >> 8);
  }
  for (char& b : f32) b = static_cast<char>(rng());
  for (float scale : {1.0f / 255, 0.1f, 7.3e-3f, 3.0e5f}) {
    planes.push_back({PlaneDtype::kUint8, u8, scale, -1.7f});
  }
  planes.push_back({PlaneDtype::kFloat16, f16});
  planes.push_back({PlaneDtype::kFloat32, f32});
  for (const WirePlaneView& plane : planes) {
    std::vector<float> decoded(plane.data.size() / DtypeSize(plane.dtype));
    ASSERT_TRUE(DecodePlane(plane, "p", decoded).ok());
    for (std::size_t i = 0; i < decoded.size(); ++i) {
      ASSERT_EQ(std::bit_cast<uint32_t>(DecodeCell(plane, i)), std::bit_cast<uint32_t>(decoded[i]))
          << DtypeName(plane.dtype) << " cell " << i;
    }
  }
  EXPECT_TRUE(std::isnan(DecodeCell({PlaneDtype::kUnspecified, u8}, 0)));
}

// AnyUint8SumAbove against the float sums of the decoded bytes, at every byte of `a` and right
// at the first byte of `b` whose sum exceeds the limit, alone and hidden in a long plane (so the
// vector body, its tail and the byte-sum bound all decide it).
TEST(AnyUint8SumAbove, ExactAtEveryBoundary) {
  struct Case {
    float a_scale, a_offset, b_scale, b_offset, limit;
  };
  const Case cases[] = {
      {1.0f / 255, 0.0f, 1.0f / 255, 0.0f, 1.0f},          // sums of exactly 1 at x + y = 255
      {1.0f / 255, 0.0f, 1.0f / 255, 0.0f, 1.0f + 1e-3f},  // the server's tolerance
      {3.1e-3f, 0.05f, 2.2e-3f, 0.1f, 0.9f},               // per-plane affine maps
      {7.0e-3f, -0.4f, 1.0e-3f, 0.3f, 0.75f},              // a negative offset
      {-1.0f / 255, 1.0f, 1.0f / 255, 0.0f, 1.0f},         // a decreasing map: the float pass
      {1.0e-6f, 0.0f, 1.0e-6f, 0.0f, 1.0f},                // no byte pair can exceed
  };
  // DecodeCell: DecodePlane's value bit for bit, without its checks (which refuse scale <= 0).
  auto decoded = [](int q, float scale, float offset) {
    const std::string byte(1, static_cast<char>(q));
    return DecodeCell({PlaneDtype::kUint8, byte, scale, offset}, 0);
  };
  std::mt19937 rng(5);
  int exceeding = 0;
  for (const Case& c : cases) {
    for (int x = 0; x < 256; ++x) {
      const float ax = decoded(x, c.a_scale, c.a_offset);
      for (int y = 0; y < 256; ++y) {
        const bool above = ax + decoded(y, c.b_scale, c.b_offset) > c.limit;
        const bool previous_above = y > 0 && ax + decoded(y - 1, c.b_scale, c.b_offset) > c.limit;
        // Only where the answer changes along y (and at y = 0): the boundaries.
        if (y > 0 && above == previous_above) continue;
        exceeding += above;
        const std::string one_a(1, static_cast<char>(x)), one_b(1, static_cast<char>(y));
        ASSERT_EQ(AnyUint8SumAbove({PlaneDtype::kUint8, one_a, c.a_scale, c.a_offset},
                                   {PlaneDtype::kUint8, one_b, c.b_scale, c.b_offset}, c.limit),
                  above)
            << "x " << x << " y " << y << " limit " << c.limit;
        // The pair among 1000 cells of zeros (never above in these cases), at a random place.
        std::string long_a(1000, '\0'), long_b(1000, '\0');
        const std::size_t at = rng() % long_a.size();
        long_a[at] = static_cast<char>(x);
        long_b[at] = static_cast<char>(y);
        ASSERT_EQ(AnyUint8SumAbove({PlaneDtype::kUint8, long_a, c.a_scale, c.a_offset},
                                   {PlaneDtype::kUint8, long_b, c.b_scale, c.b_offset}, c.limit),
                  above)
            << "x " << x << " y " << y << " at " << at;
      }
    }
  }
  EXPECT_GT(exceeding, 500);  // the cases reach the limit
}

TEST(DecodePlane, ByteCountMessageWithShape) {
  const std::string bytes(600 * 600 * 4 - 4, '\0');
  std::vector<float> out(600 * 600);
  const absl::Status status =
      DecodePlane(View(PlaneDtype::kFloat32, bytes), "grid.vel_x", 600, 600, out);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(Message(status),
            "grid.vel_x.data: expected 1440000 bytes (600 x 600 FLOAT32), got 1439996");
}

TEST(DecodePlane, WrongByteCountsForEveryDtype) {
  std::vector<float> out(10, 42.0f);
  for (PlaneDtype dtype : {PlaneDtype::kFloat32, PlaneDtype::kFloat16, PlaneDtype::kUint8}) {
    const std::size_t right = 10 * DtypeSize(dtype);
    for (std::size_t size : {std::size_t{0}, right - 1, right + 1, 2 * right}) {
      const std::string bytes(size, '\x01');
      const absl::Status status = DecodePlane(View(dtype, bytes, 1.0f, 0.0f), "grid.var_vy", out);
      EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
      EXPECT_EQ(Message(status), "grid.var_vy.data: expected " + std::to_string(right) +
                                     " bytes (10 cells " + std::string(DtypeName(dtype)) +
                                     "), got " + std::to_string(size));
    }
  }
  for (float v : out) EXPECT_EQ(v, 42.0f);  // untouched on failure
}

TEST(DecodePlane, RejectsUnspecifiedAndUnknownDtype) {
  std::vector<float> out(2);
  const std::string bytes(8, '\0');
  absl::Status status = DecodePlane(View(PlaneDtype::kUnspecified, bytes), "grid.occ_mass", out);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(Message(status),
            "grid.occ_mass.dtype: expected FLOAT32, FLOAT16 or UINT8, got UNSPECIFIED");
  status = DecodePlane(View(static_cast<PlaneDtype>(7), bytes), "grid.occ_mass", out);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(Message(status), HasSubstr("got unknown dtype 7"));
}

TEST(DecodePlane, RejectsBadUint8Affine) {
  std::vector<float> out(3, 42.0f);
  const std::string bytes(3, '\x05');
  for (float scale : {0.0f, -1.0f, kNaN, kInf}) {
    const absl::Status status = DecodePlane(View(PlaneDtype::kUint8, bytes, scale, 0.0f), "p", out);
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << scale;
    EXPECT_THAT(Message(status), HasSubstr("p.scale: expected a finite value > 0 for UINT8"));
  }
  for (float offset : {kNaN, kInf, -kInf}) {
    const absl::Status status =
        DecodePlane(View(PlaneDtype::kUint8, bytes, 1.0f, offset), "p", out);
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << offset;
    EXPECT_THAT(Message(status), HasSubstr("p.offset: expected a finite value for UINT8"));
  }
  for (float v : out) EXPECT_EQ(v, 42.0f);
  // Scale and offset are not looked at for float dtypes.
  const std::string f32(12, '\0');
  EXPECT_TRUE(DecodePlane(View(PlaneDtype::kFloat32, f32, kNaN, kNaN), "p", out).ok());
}

TEST(DecodePlane, EmptyPlane) {
  std::vector<float> out;
  EXPECT_TRUE(DecodePlane(View(PlaneDtype::kFloat32, ""), "p", out).ok());
  EXPECT_TRUE(EncodePlane(out, PlaneDtype::kFloat16).empty());
  EXPECT_TRUE(EncodePlane(std::vector<float>{1.0f}, PlaneDtype::kUnspecified).empty());
}

}  // namespace
}  // namespace dog
