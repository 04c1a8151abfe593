#include "core/io/npy_writer.h"

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/core/io/test_files.h"

namespace dog::io {
namespace {

using ::dog::io::testing::Exists;
using ::dog::io::testing::ReadAll;
using ::testing::HasSubstr;

// A parsed .npy file (independent of the writer's code).
struct ParsedNpy {
  int major = 0;
  int minor = 0;
  std::size_t data_offset = 0;
  std::string dict;  // header text without trailing padding and newline
  std::string data;
};

ParsedNpy Parse(const std::string& bytes) {
  ParsedNpy out;
  EXPECT_GE(bytes.size(), 10u);
  EXPECT_EQ(bytes.substr(0, 6), std::string("\x93NUMPY", 6));
  out.major = static_cast<unsigned char>(bytes[6]);
  out.minor = static_cast<unsigned char>(bytes[7]);
  const std::size_t header_len =
      static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
  out.data_offset = 10 + header_len;
  EXPECT_LE(out.data_offset, bytes.size());
  const std::string header = bytes.substr(10, header_len);
  EXPECT_EQ(header.back(), '\n');
  std::string dict = header.substr(0, header.size() - 1);
  while (!dict.empty() && dict.back() == ' ') dict.pop_back();
  out.dict = dict;
  out.data = bytes.substr(out.data_offset);
  return out;
}

template <typename T>
std::string RawBytes(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

class NpyWriterTest : public ::dog::io::testing::ScratchFiles {};

TEST_F(NpyWriterTest, Float32MatrixParsesBack) {
  const std::string path = ScratchPath("m.npy");
  const std::vector<float> values = {0.0f, 1.5f, -2.25f, 3.0e8f, 1e-7f, 42.0f};
  const int64_t shape[] = {2, 3};
  ASSERT_TRUE(WriteNpy(path, shape, std::span<const float>(values)).ok());
  const ParsedNpy npy = Parse(ReadAll(path));
  EXPECT_EQ(npy.major, 1);
  EXPECT_EQ(npy.minor, 0);
  EXPECT_EQ(npy.data_offset % 64, 0u);
  EXPECT_EQ(npy.dict, "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }");
  EXPECT_EQ(npy.data, RawBytes(values));
  EXPECT_FALSE(Exists(path + ".partial"));
}

TEST_F(NpyWriterTest, EveryDtypeAndRank) {
  const std::vector<uint8_t> u8 = {0, 1, 2, 255};
  const std::vector<uint16_t> f16 = {0x3c00, 0xc000, 0x7bff, 0x0001};  // 1, -2, 65504, denormal
  std::vector<int32_t> i32(2 * 3 * 4);
  for (std::size_t i = 0; i < i32.size(); ++i) i32[i] = static_cast<int32_t>(i) - 7;
  const std::vector<float> scalar = {3.5f};

  const std::string pu8 = ScratchPath("u8.npy");
  const std::string pf16 = ScratchPath("f16.npy");
  const std::string pi32 = ScratchPath("i32.npy");
  const std::string ps = ScratchPath("s.npy");
  const int64_t shape_u8[] = {4};
  const int64_t shape_f16[] = {2, 2};
  const int64_t shape_i32[] = {2, 3, 4};
  ASSERT_TRUE(WriteNpy(pu8, shape_u8, std::span<const uint8_t>(u8)).ok());
  ASSERT_TRUE(WriteNpyFloat16(pf16, shape_f16, f16).ok());
  ASSERT_TRUE(WriteNpy(pi32, shape_i32, std::span<const int32_t>(i32)).ok());
  ASSERT_TRUE(WriteNpy(ps, {}, std::span<const float>(scalar)).ok());

  const ParsedNpy a = Parse(ReadAll(pu8));
  EXPECT_EQ(a.dict, "{'descr': '|u1', 'fortran_order': False, 'shape': (4,), }");
  EXPECT_EQ(a.data, RawBytes(u8));
  const ParsedNpy b = Parse(ReadAll(pf16));
  EXPECT_EQ(b.dict, "{'descr': '<f2', 'fortran_order': False, 'shape': (2, 2), }");
  EXPECT_EQ(b.data, std::string("\x00\x3c\x00\xc0\xff\x7b\x01\x00", 8));
  const ParsedNpy c = Parse(ReadAll(pi32));
  EXPECT_EQ(c.dict, "{'descr': '<i4', 'fortran_order': False, 'shape': (2, 3, 4), }");
  EXPECT_EQ(c.data, RawBytes(i32));
  const ParsedNpy d = Parse(ReadAll(ps));
  EXPECT_EQ(d.dict, "{'descr': '<f4', 'fortran_order': False, 'shape': (), }");
  EXPECT_EQ(d.data, RawBytes(scalar));
  for (const ParsedNpy* p : {&a, &b, &c, &d}) EXPECT_EQ(p->data_offset % 64, 0u);
}

TEST_F(NpyWriterTest, PreambleIsPaddedTo64BytesForManyShapes) {
  std::vector<int64_t> shape;
  for (int rank = 0; rank < 20; ++rank) {
    absl::StatusOr<std::string> preamble = NpyPreamble(NpyDtype::kFloat32, shape);
    ASSERT_TRUE(preamble.ok());
    EXPECT_EQ(preamble->size() % 64, 0u) << "rank " << rank;
    EXPECT_EQ(preamble->back(), '\n');
    const int64_t dims[] = {1, 10, 100, 1};  // varying text length, no overflow
    shape.push_back(dims[rank % 4]);
  }
  const int64_t empty_dim[] = {0, 5};
  const std::string pe = ScratchPath("e.npy");
  ASSERT_TRUE(WriteNpy(pe, empty_dim, std::span<const float>()).ok());
  EXPECT_EQ(Parse(ReadAll(pe)).dict, "{'descr': '<f4', 'fortran_order': False, 'shape': (0, 5), }");
  EXPECT_EQ(Parse(ReadAll(pe)).data, "");
}

TEST_F(NpyWriterTest, WrongSizeOrShapeWritesNothing) {
  const std::string path = ScratchPath("bad.npy");
  const std::vector<float> values(5);
  const int64_t shape[] = {2, 3};
  absl::Status status = WriteNpy(path, shape, std::span<const float>(values));
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr("20 bytes, expected 24"));
  const int64_t negative[] = {-1, 3};
  EXPECT_EQ(WriteNpy(path, negative, std::span<const float>(values)).code(),
            absl::StatusCode::kInvalidArgument);
  const int64_t overflow[] = {int64_t{1} << 40, int64_t{1} << 40};
  EXPECT_EQ(WriteNpy(path, overflow, std::span<const float>(values)).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_FALSE(Exists(path));
  EXPECT_FALSE(Exists(path + ".partial"));
  const int64_t ok_shape[] = {5};
  EXPECT_EQ(
      WriteNpy(ScratchPath("d") + "/no/dir/x.npy", ok_shape, std::span<const float>(values)).code(),
      absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace dog::io
