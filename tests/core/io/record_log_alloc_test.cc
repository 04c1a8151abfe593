// Checks that a record's length field never drives an allocation by itself: a length above
// kMaxRecordBytes is rejected before any payload allocation, and a length within the limit but
// beyond the end of the data allocates at most one read chunk.
// tests/util/largest_allocation.h records the largest request of this test binary.
#include <cstdint>
#include <string>

#include "core/io/record_log.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/core/io/test_files.h"
#include "tests/util/largest_allocation.h"

namespace dog::io {
namespace {

using ::testing::HasSubstr;

constexpr std::size_t kChunkLimit = 1u << 20;  // payload read chunk (record_framing.cc)

std::string RecordingWithLength(uint32_t length) {
  std::string bytes(kRecordingMagic);
  for (int i = 0; i < 4; ++i) bytes.push_back(static_cast<char>((length >> (8 * i)) & 0xffu));
  bytes.append(4, '\0');  // CRC
  bytes.push_back(2);     // kGrid
  bytes.append(100, 'p');
  return bytes;
}

class RecordLogAllocTest : public ::dog::io::testing::ScratchFiles {};

TEST_F(RecordLogAllocTest, OversizedLengthIsRejectedWithoutAllocating) {
  for (uint32_t length : {kMaxRecordBytes + 1, 0xffffffffu}) {
    const std::string bytes = RecordingWithLength(length);
    dog::testing::ResetLargestAllocation();
    RecordParser parser(bytes);
    absl::StatusOr<std::optional<Record>> r = parser.Next();
    const std::size_t largest = dog::testing::LargestAllocation();
    EXPECT_EQ(r.status().code(), absl::StatusCode::kDataLoss);
    EXPECT_THAT(r.status().message(), HasSubstr("exceeds the limit"));
    EXPECT_LT(largest, 4096u) << "an allocation followed the length field";
  }
}

TEST_F(RecordLogAllocTest, LengthBeyondTheDataAllocatesAtMostOneChunk) {
  const std::string bytes = RecordingWithLength(kMaxRecordBytes);
  dog::testing::ResetLargestAllocation();
  RecordParser parser(bytes);
  absl::StatusOr<std::optional<Record>> r = parser.Next();
  EXPECT_EQ(r.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(r.status().message(), HasSubstr("truncated payload (100 of 268435456 bytes)"));
  EXPECT_LE(dog::testing::LargestAllocation(), kChunkLimit + 64);

  const std::string path = ScratchPath("huge_length.dogrec");
  io::testing::WriteAll(path, bytes);
  absl::StatusOr<RecordReader> reader = RecordReader::Open(path);
  ASSERT_TRUE(reader.ok()) << reader.status();
  dog::testing::ResetLargestAllocation();
  EXPECT_EQ(reader->Next().status().code(), absl::StatusCode::kDataLoss);
  EXPECT_LE(dog::testing::LargestAllocation(), kChunkLimit + 64);
}

}  // namespace
}  // namespace dog::io
