// FrameSource on recordings without any frame (regressions found by dogrec_frames_fuzzer,
// tests/fuzz/dogrec; docs/reliability.md "Fuzzing").
#include "client/dogctl/frame_source.h"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

#include "core/io/record_log.h"
#include "dog/v1/recording.pb.h"
#include "gtest/gtest.h"

namespace dog::dogctl {
namespace {

std::string WriteBytes(const std::string& name, std::string_view bytes) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            (name + "_" + std::to_string(::getpid()) + ".dogrec"))
                               .string();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  EXPECT_NE(f, nullptr);
  std::fwrite(bytes.data(), 1, bytes.size(), f);
  std::fclose(f);
  return path;
}

// Only the 8-byte magic: a valid recording of zero records. Open() used to dereference the
// empty first record (undefined behaviour; AddressSanitizer: bad-free).
TEST(FrameSourceEmptyTest, MagicOnlyHasNoFrames) {
  const std::string path = WriteBytes("frame_source_magic_only", io::kRecordingMagic);
  auto source = FrameSource::Open(path);
  ASSERT_TRUE(source.ok()) << source.status();
  EXPECT_FALSE(source->header().has_value());
  for (int again = 0; again < 2; ++again) {
    auto next = source->Next();
    ASSERT_TRUE(next.ok()) << next.status();
    EXPECT_FALSE(next->has_value());
  }
  auto frames = CountFrames(path);
  ASSERT_TRUE(frames.ok());
  EXPECT_EQ(*frames, 0u);
  auto scan = ScanRecording(path);
  ASSERT_TRUE(scan.ok());
  EXPECT_EQ(scan->frames, 0u);
  EXPECT_EQ(ReadFrame(path, 0).status().code(), absl::StatusCode::kOutOfRange);
  std::filesystem::remove(path);
}

// A header and nothing else.
TEST(FrameSourceEmptyTest, HeaderOnlyHasNoFrames) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("frame_source_header_only_" + std::to_string(::getpid()) + ".dogrec"))
                               .string();
  {
    auto writer = io::RecordWriter::Create(path);
    ASSERT_TRUE(writer.ok());
    v1::RecordingHeader header;
    header.set_producer("test");
    ASSERT_TRUE(writer->Append(io::RecordType::kHeader, header.SerializeAsString()).ok());
    ASSERT_TRUE(writer->Close().ok());
  }
  auto source = FrameSource::Open(path);
  ASSERT_TRUE(source.ok()) << source.status();
  EXPECT_TRUE(source->header().has_value());
  auto next = source->Next();
  ASSERT_TRUE(next.ok()) << next.status();
  EXPECT_FALSE(next->has_value());
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace dog::dogctl
