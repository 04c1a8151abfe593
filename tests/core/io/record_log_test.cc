#include "core/io/record_log.h"

#include <zlib.h>

#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "absl/strings/str_format.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/core/io/test_files.h"

namespace dog::io {
namespace {

using ::dog::io::testing::Exists;
using ::dog::io::testing::ReadAll;
using ::dog::io::testing::WriteAll;
using ::testing::HasSubstr;

struct Spec {
  RecordType type;
  std::string payload;
};

std::string Payload(std::size_t size, uint32_t seed) {
  std::mt19937 rng(seed);
  std::string s(size, '\0');
  for (char& c : s) c = static_cast<char>(rng() & 0xffu);
  return s;
}

// Header, then per frame a grid, and for some frames ground truth and a result.
std::vector<Spec> MakeSpecs(int frames) {
  std::vector<Spec> specs = {{RecordType::kHeader, Payload(17, 1)}};
  for (int f = 0; f < frames; ++f) {
    const std::size_t grid_size = f == 3 ? 0 : (f == 5 ? 100000 : 50 + 7 * f);
    specs.push_back({RecordType::kGrid, Payload(grid_size, 100 + f)});
    if (f % 2 == 0) specs.push_back({RecordType::kGroundTruth, Payload(30 + f, 200 + f)});
    if (f % 3 == 0) specs.push_back({RecordType::kResult, Payload(f == 0 ? 0 : 11, 300 + f)});
  }
  return specs;
}

void PutLe32(uint32_t v, std::string& out) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
}

// Independent encoding of one record (does not use the library).
std::string EncodeRecord(uint8_t type, const std::string& payload) {
  uLong crc = crc32(0L, Z_NULL, 0);
  crc = crc32(crc, &type, 1);
  crc =
      crc32(crc, reinterpret_cast<const Bytef*>(payload.data()), static_cast<uInt>(payload.size()));
  std::string out;
  PutLe32(static_cast<uint32_t>(payload.size()), out);
  PutLe32(static_cast<uint32_t>(crc), out);
  out.push_back(static_cast<char>(type));
  out += payload;
  return out;
}

std::string EncodeRecording(const std::vector<Spec>& specs) {
  std::string out(kRecordingMagic);
  for (const Spec& s : specs) out += EncodeRecord(static_cast<uint8_t>(s.type), s.payload);
  return out;
}

// Byte offset of each record's length field.
std::vector<uint64_t> Offsets(const std::vector<Spec>& specs) {
  std::vector<uint64_t> offsets;
  uint64_t at = kRecordingMagic.size();
  for (const Spec& s : specs) {
    offsets.push_back(at);
    at += 9 + s.payload.size();
  }
  return offsets;
}

std::vector<uint64_t> FrameIndices(const std::vector<Spec>& specs) {
  std::vector<uint64_t> frames;
  uint64_t grids = 0;
  for (const Spec& s : specs) {
    frames.push_back(grids);
    if (s.type == RecordType::kGrid) ++grids;
  }
  return frames;
}

std::string WriteRecording(const std::string& path, const std::vector<Spec>& specs) {
  absl::StatusOr<RecordWriter> writer = RecordWriter::Create(path);
  EXPECT_TRUE(writer.ok()) << writer.status();
  for (const Spec& s : specs) EXPECT_TRUE(writer->Append(s.type, s.payload).ok());
  EXPECT_TRUE(writer->Close().ok());
  return ReadAll(path);
}

// Reads `count` records from `next` and checks each against specs[0..count).
template <typename Source>
void ExpectIntactPrefix(Source& source, const std::vector<Spec>& specs, std::size_t count) {
  const std::vector<uint64_t> offsets = Offsets(specs);
  const std::vector<uint64_t> frames = FrameIndices(specs);
  for (std::size_t i = 0; i < count; ++i) {
    absl::StatusOr<std::optional<Record>> r = source.Next();
    ASSERT_TRUE(r.ok()) << "record " << i << ": " << r.status();
    ASSERT_TRUE(r->has_value()) << "record " << i << " missing";
    const Record& rec = **r;
    EXPECT_EQ(rec.type, specs[i].type) << i;
    EXPECT_EQ(rec.payload, specs[i].payload) << i;
    EXPECT_EQ(rec.record_index, i);
    EXPECT_EQ(rec.frame_index, frames[i]) << i;
    EXPECT_EQ(rec.byte_offset, offsets[i]) << i;
  }
}

class RecordLogTest : public ::dog::io::testing::ScratchFiles {};
class RecordWriterTest : public ::dog::io::testing::ScratchFiles {};

TEST_F(RecordLogTest, RoundTripAllTypesThroughReaderAndParser) {
  const std::vector<Spec> specs = MakeSpecs(12);
  const std::string path = ScratchPath("round.dogrec");
  const std::string bytes = WriteRecording(path, specs);

  absl::StatusOr<RecordReader> reader = RecordReader::Open(path);
  ASSERT_TRUE(reader.ok()) << reader.status();
  ExpectIntactPrefix(*reader, specs, specs.size());
  for (int i = 0; i < 2; ++i) {  // clean end, and it stays at the end
    absl::StatusOr<std::optional<Record>> end = reader->Next();
    ASSERT_TRUE(end.ok()) << end.status();
    EXPECT_FALSE(end->has_value());
  }

  RecordParser parser(bytes);
  ExpectIntactPrefix(parser, specs, specs.size());
  absl::StatusOr<std::optional<Record>> end = parser.Next();
  ASSERT_TRUE(end.ok());
  EXPECT_FALSE(end->has_value());
}

TEST_F(RecordLogTest, FrameIndexCountsPrecedingGrids) {
  const std::vector<Spec> specs = {{RecordType::kHeader, "h"},       {RecordType::kGrid, "g0"},
                                   {RecordType::kGroundTruth, "t0"}, {RecordType::kGrid, "g1"},
                                   {RecordType::kResult, "r1"},      {RecordType::kGrid, "g2"}};
  const std::string bytes = EncodeRecording(specs);
  RecordParser parser(bytes);
  const uint64_t expected[] = {0, 0, 1, 1, 2, 2};
  for (uint64_t frame : expected) {
    absl::StatusOr<std::optional<Record>> r = parser.Next();
    ASSERT_TRUE(r.ok() && r->has_value());
    EXPECT_EQ((*r)->frame_index, frame) << (*r)->payload;
  }
}

TEST_F(RecordLogTest, WriterLayoutMatchesIndependentEncoding) {
  const std::vector<Spec> specs = MakeSpecs(4);
  EXPECT_EQ(WriteRecording(ScratchPath("layout.dogrec"), specs), EncodeRecording(specs));
}

TEST_F(RecordLogTest, MagicOnlyIsAnEmptyRecording) {
  RecordParser parser(kRecordingMagic);
  absl::StatusOr<std::optional<Record>> r = parser.Next();
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->has_value());
}

void ExpectTruncationAtEveryByteOfLastRecord(const std::vector<Spec>& specs) {
  const std::string bytes = EncodeRecording(specs);
  const std::size_t last = specs.size() - 1;
  const uint64_t last_offset = Offsets(specs)[last];
  const uint64_t last_frame = FrameIndices(specs)[last];
  for (std::size_t cut = last_offset; cut < bytes.size(); ++cut) {
    SCOPED_TRACE(absl::StrFormat("cut at byte %d", cut));
    RecordParser parser(std::string_view(bytes).substr(0, cut));
    ExpectIntactPrefix(parser, specs, last);
    absl::StatusOr<std::optional<Record>> r = parser.Next();
    if (cut == last_offset) {  // the cut falls between records: a shorter, intact recording
      ASSERT_TRUE(r.ok()) << r.status();
      EXPECT_FALSE(r->has_value());
      continue;
    }
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), absl::StatusCode::kDataLoss);
    EXPECT_THAT(r.status().message(),
                HasSubstr(absl::StrFormat("record %d (frame %d) at byte %d: truncated", last,
                                          last_frame, last_offset)));
    EXPECT_THAT(r.status().message(),
                HasSubstr(cut - last_offset < 9 ? "record header" : "payload"));
  }
}

TEST_F(RecordLogTest, TruncatedGridAtEveryByteKeepsEarlierFrames) {
  std::vector<Spec> specs = MakeSpecs(6);
  specs.push_back({RecordType::kGrid, Payload(40, 7)});
  ExpectTruncationAtEveryByteOfLastRecord(specs);
}

TEST_F(RecordLogTest, TruncatedGroundTruthAtEveryByteKeepsEarlierFrames) {
  std::vector<Spec> specs = MakeSpecs(3);
  specs.push_back({RecordType::kGroundTruth, Payload(25, 8)});
  ExpectTruncationAtEveryByteOfLastRecord(specs);
}

TEST_F(RecordLogTest, ReaderReportsTruncatedFileWithFrame) {
  std::vector<Spec> specs = MakeSpecs(5);
  specs.push_back({RecordType::kGrid, Payload(64, 9)});
  const std::string bytes = EncodeRecording(specs);
  const std::string path = ScratchPath("truncated.dogrec");
  const uint64_t last_offset = Offsets(specs).back();
  for (std::size_t cut : {last_offset + 1, last_offset + 9, bytes.size() - 1}) {
    WriteAll(path, bytes.substr(0, cut));
    absl::StatusOr<RecordReader> reader = RecordReader::Open(path);
    ASSERT_TRUE(reader.ok()) << reader.status();
    ExpectIntactPrefix(*reader, specs, specs.size() - 1);
    absl::StatusOr<std::optional<Record>> r = reader->Next();
    ASSERT_EQ(r.status().code(), absl::StatusCode::kDataLoss) << r.status();
    EXPECT_THAT(r.status().message(),
                HasSubstr(absl::StrFormat("record %d (frame %d) at byte %d: truncated",
                                          specs.size() - 1, 5, last_offset)));
    // The reader stays at the error.
    absl::StatusOr<std::optional<Record>> again = reader->Next();
    EXPECT_EQ(again.status(), r.status());
  }
}

// Flips one bit of `bytes` at `byte` and expects the record at `index` to fail with `needle`
// after every earlier record was read intact.
void ExpectFlipDetected(const std::vector<Spec>& specs, std::size_t index, std::size_t byte,
                        int bit, const std::string& needle) {
  std::string bytes = EncodeRecording(specs);
  bytes[byte] = static_cast<char>(bytes[byte] ^ (1 << bit));
  RecordParser parser(bytes);
  ExpectIntactPrefix(parser, specs, index);
  absl::StatusOr<std::optional<Record>> r = parser.Next();
  ASSERT_FALSE(r.ok()) << "flip of bit " << bit << " at byte " << byte << " not detected";
  EXPECT_EQ(r.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(r.status().message(),
              HasSubstr(absl::StrFormat("record %d (frame %d) at byte %d: ", index,
                                        FrameIndices(specs)[index], Offsets(specs)[index])));
  EXPECT_THAT(r.status().message(), HasSubstr(needle));
  EXPECT_EQ(parser.Next().status(), r.status());  // sticky
}

TEST_F(RecordLogTest, EveryPayloadBitFlipIsAChecksumMismatch) {
  const std::vector<Spec> specs = MakeSpecs(4);
  const std::size_t index = 4;  // a grid record in the middle
  ASSERT_EQ(specs[index].type, RecordType::kGrid);
  const uint64_t payload_start = Offsets(specs)[index] + 9;
  for (std::size_t b = 0; b < specs[index].payload.size(); ++b) {
    for (int bit = 0; bit < 8; ++bit) {
      ExpectFlipDetected(specs, index, payload_start + b, bit, "checksum mismatch");
    }
  }
}

TEST_F(RecordLogTest, CrcAndTypeBitFlipsAreChecksumMismatches) {
  const std::vector<Spec> specs = MakeSpecs(4);
  const std::size_t index = 3;
  const uint64_t offset = Offsets(specs)[index];
  for (std::size_t b = offset + 4; b < offset + 9; ++b) {
    for (int bit = 0; bit < 8; ++bit) ExpectFlipDetected(specs, index, b, bit, "checksum mismatch");
  }
}

TEST_F(RecordLogTest, ChecksumMessageNamesStoredAndComputedValues) {
  const std::vector<Spec> specs = {{RecordType::kHeader, "hdr"}, {RecordType::kGrid, "abc"}};
  std::string bytes = EncodeRecording(specs);
  const uint64_t offset = Offsets(specs)[1];
  bytes[offset + 9] = 'x';  // payload "xbc"
  const uint8_t type = 2;
  uLong stored =
      crc32(crc32(crc32(0L, Z_NULL, 0), &type, 1), reinterpret_cast<const Bytef*>("abc"), 3);
  uLong computed =
      crc32(crc32(crc32(0L, Z_NULL, 0), &type, 1), reinterpret_cast<const Bytef*>("xbc"), 3);
  RecordParser parser(bytes);
  ASSERT_TRUE(parser.Next().ok());
  absl::StatusOr<std::optional<Record>> r = parser.Next();
  EXPECT_EQ(r.status(),
            absl::DataLossError(absl::StrFormat(
                "record 1 (frame 0) at byte %d: checksum mismatch (stored 0x%08x, computed 0x%08x)",
                offset, static_cast<uint32_t>(stored), static_cast<uint32_t>(computed))));
}

TEST_F(RecordLogTest, LengthBitFlipsAreDetected) {
  const std::vector<Spec> specs = MakeSpecs(4);
  const std::size_t index = 5;
  const uint64_t offset = Offsets(specs)[index];
  for (std::size_t b = offset; b < offset + 4; ++b) {
    for (int bit = 0; bit < 8; ++bit) {
      std::string bytes = EncodeRecording(specs);
      bytes[b] = static_cast<char>(bytes[b] ^ (1 << bit));
      RecordParser parser(bytes);
      ExpectIntactPrefix(parser, specs, index);
      absl::StatusOr<std::optional<Record>> r = parser.Next();
      ASSERT_EQ(r.status().code(), absl::StatusCode::kDataLoss) << "byte " << b << " bit " << bit;
      EXPECT_THAT(r.status().message(),
                  HasSubstr(absl::StrFormat("record %d (frame %d) at byte %d: ", index,
                                            FrameIndices(specs)[index], offset)));
    }
  }
}

TEST_F(RecordLogTest, LengthAboveLimitIsRejected) {
  std::string bytes(kRecordingMagic);
  PutLe32(kMaxRecordBytes + 1, bytes);
  PutLe32(0, bytes);
  bytes.push_back(2);
  bytes += "some bytes";
  RecordParser parser(bytes);
  EXPECT_EQ(parser.Next().status(),
            absl::DataLossError(absl::StrFormat(
                "record 0 (frame 0) at byte 8: length %d exceeds the limit of %d bytes",
                kMaxRecordBytes + 1, kMaxRecordBytes)));
}

TEST_F(RecordLogTest, UnknownTypeWithValidChecksumIsRejected) {
  std::string bytes = EncodeRecording({{RecordType::kHeader, "h"}, {RecordType::kGrid, "g"}});
  const std::size_t offset = bytes.size();
  bytes += EncodeRecord(9, "payload");
  RecordParser parser(bytes);
  ASSERT_TRUE(parser.Next().ok());
  ASSERT_TRUE(parser.Next().ok());
  EXPECT_EQ(parser.Next().status(),
            absl::DataLossError(
                absl::StrFormat("record 2 (frame 1) at byte %d: unknown record type 9", offset)));
  for (uint8_t type : {uint8_t{0}, uint8_t{5}, uint8_t{255}}) {
    const std::string one = std::string(kRecordingMagic) + EncodeRecord(type, "");
    RecordParser p(one);
    EXPECT_THAT(p.Next().status().message(), HasSubstr("unknown record type"));
  }
}

TEST_F(RecordLogTest, BadMagicIsDataLoss) {
  std::string wrong_version(kRecordingMagic);
  wrong_version[7] = 2;
  for (const std::string& bytes :
       {wrong_version + EncodeRecord(1, "h"), std::string("PK\3\4 a zip file"), std::string()}) {
    RecordParser parser(bytes);
    absl::StatusOr<std::optional<Record>> r = parser.Next();
    EXPECT_EQ(r.status().code(), absl::StatusCode::kDataLoss);
    EXPECT_THAT(r.status().message(), HasSubstr("not a .dogrec file (bad magic)"));
    EXPECT_EQ(parser.Next().status(), r.status());
  }
  EXPECT_EQ(RecordParser(wrong_version).Next().status(),
            absl::DataLossError("not a .dogrec file (bad magic)"));
}

TEST_F(RecordLogTest, ReaderOpenChecksExistenceAndMagic) {
  const std::string missing = ScratchPath("missing.dogrec");
  EXPECT_EQ(RecordReader::Open(missing).status().code(), absl::StatusCode::kNotFound);

  const std::string bad = ScratchPath("bad.dogrec");
  WriteAll(bad, "not a recording at all");
  absl::StatusOr<RecordReader> reader = RecordReader::Open(bad);
  EXPECT_EQ(reader.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(reader.status().message(), HasSubstr("not a .dogrec file (bad magic)"));

  const std::string empty = ScratchPath("empty.dogrec");
  WriteAll(empty, "");
  EXPECT_EQ(RecordReader::Open(empty).status().code(), absl::StatusCode::kDataLoss);
}

TEST_F(RecordLogTest, ReaderIsMovable) {
  const std::vector<Spec> specs = MakeSpecs(2);
  const std::string path = ScratchPath("move.dogrec");
  WriteRecording(path, specs);
  absl::StatusOr<RecordReader> opened = RecordReader::Open(path);
  ASSERT_TRUE(opened.ok());
  RecordReader reader = std::move(*opened);
  ASSERT_TRUE(reader.Next().ok());
  RecordReader moved = std::move(reader);
  absl::StatusOr<std::optional<Record>> second = moved.Next();
  ASSERT_TRUE(second.ok() && second->has_value());
  EXPECT_EQ((*second)->record_index, 1u);
}

TEST_F(RecordWriterTest, NothingAtFinalPathBeforeClose) {
  const std::string path = ScratchPath("atomic.dogrec");
  absl::StatusOr<RecordWriter> writer = RecordWriter::Create(path);
  ASSERT_TRUE(writer.ok()) << writer.status();
  ASSERT_TRUE(writer->Append(RecordType::kHeader, "header").ok());
  ASSERT_TRUE(writer->Append(RecordType::kGrid, "grid").ok());
  EXPECT_FALSE(Exists(path));
  EXPECT_TRUE(Exists(path + ".partial"));
  ASSERT_TRUE(writer->Close().ok());
  EXPECT_TRUE(Exists(path));
  EXPECT_FALSE(Exists(path + ".partial"));
  EXPECT_EQ(ReadAll(path),
            EncodeRecording({{RecordType::kHeader, "header"}, {RecordType::kGrid, "grid"}}));
  EXPECT_EQ(writer->Append(RecordType::kGrid, "late").code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(writer->Close().code(), absl::StatusCode::kFailedPrecondition);
}

TEST_F(RecordWriterTest, AbandonedWriterLeavesNothing) {
  const std::string path = ScratchPath("abandoned.dogrec");
  {
    absl::StatusOr<RecordWriter> writer = RecordWriter::Create(path);
    ASSERT_TRUE(writer.ok());
    ASSERT_TRUE(writer->Append(RecordType::kHeader, "header").ok());
    RecordWriter moved = std::move(*writer);  // ownership moves; the moved-from one is inert
    ASSERT_TRUE(moved.Append(RecordType::kGrid, "grid").ok());
    EXPECT_EQ(writer->Append(RecordType::kGrid, "x").code(), absl::StatusCode::kFailedPrecondition);
  }
  EXPECT_FALSE(Exists(path));
  EXPECT_FALSE(Exists(path + ".partial"));
}

TEST_F(RecordWriterTest, CloseReplacesAnExistingFile) {
  const std::string path = ScratchPath("replace.dogrec");
  WriteAll(path, "old contents");
  absl::StatusOr<RecordWriter> writer = RecordWriter::Create(path);
  ASSERT_TRUE(writer.ok());
  EXPECT_EQ(ReadAll(path), "old contents");  // untouched until Close
  ASSERT_TRUE(writer->Close().ok());
  EXPECT_EQ(ReadAll(path), std::string(kRecordingMagic));
}

TEST_F(RecordWriterTest, RejectsUnknownTypeAndMissingDirectory) {
  const std::string path = ScratchPath("types.dogrec");
  absl::StatusOr<RecordWriter> writer = RecordWriter::Create(path);
  ASSERT_TRUE(writer.ok());
  EXPECT_EQ(writer->Append(static_cast<RecordType>(7), "x").code(),
            absl::StatusCode::kInvalidArgument);
  ASSERT_TRUE(writer->Close().ok());
  const std::string bytes = ReadAll(path);
  RecordParser parser(bytes);  // the rejected record was not written
  absl::StatusOr<std::optional<Record>> r = parser.Next();
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->has_value());

  EXPECT_EQ(RecordWriter::Create(ScratchPath("x") + "/no/such/dir/a.dogrec").status().code(),
            absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace dog::io
