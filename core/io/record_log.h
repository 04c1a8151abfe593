// The .dogrec framed record log (DESIGN §4, docs/recording-format.md). Payloads are opaque bytes
// here (serialized dog.v1 messages; see wire/ for their types).
//
// File: 8-byte magic "DOGREC\0\1", then records of
//   [u32 payload length, LE][u32 CRC-32 (zlib) of type byte + payload, LE][u8 type][payload].
// A truncated or corrupted record is reported with its record and frame index; every intact
// record before it stays readable.
#ifndef DOG_CORE_IO_RECORD_LOG_H_
#define DOG_CORE_IO_RECORD_LOG_H_

#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace dog::io {

enum class RecordType : uint8_t {
  kHeader = 1,       // dog.v1.RecordingHeader, first record of a file
  kGrid = 2,         // dog.v1.DogGrid, one per frame
  kGroundTruth = 3,  // dog.v1.GroundTruth of the preceding frame
  kResult = 4,       // dog.v1.InferenceResponse for the preceding frame
};

inline constexpr std::string_view kRecordingMagic{"DOGREC\0\1", 8};
// Largest payload accepted by the reader (and produced by the writer): 256 MiB.
inline constexpr uint32_t kMaxRecordBytes = 256u << 20;

struct Record {
  RecordType type;
  std::string payload;
  uint64_t record_index = 0;  // 0-based position in the file
  // Number of kGrid records before this one. For a kGrid that is its own 0-based frame; a
  // kGroundTruth/kResult following grid k therefore carries k + 1 (pair it with the preceding
  // kGrid, or through its payload's frame_index). In errors: every frame below it is intact.
  uint64_t frame_index = 0;
  uint64_t byte_offset = 0;  // file offset of the record's length field
};

// Appends records to a new file. Not thread-safe. Writes go to "<path>.partial" and the file is
// renamed to `path` by Close(), so an interrupted writer never leaves a complete-looking file.
class RecordWriter {
 public:
  static absl::StatusOr<RecordWriter> Create(const std::string& path);
  RecordWriter(RecordWriter&&) noexcept;
  RecordWriter& operator=(RecordWriter&&) noexcept;
  ~RecordWriter();  // without Close(): the partial file is removed

  absl::Status Append(RecordType type, std::string_view payload);
  // Flushes, fsyncs and renames into place.
  absl::Status Close();

 private:
  RecordWriter() = default;
  struct State;
  std::unique_ptr<State> state_;
};

// Reads records sequentially. Not thread-safe.
class RecordReader {
 public:
  // NOT_FOUND when the file does not exist; DATA_LOSS when the magic is wrong.
  static absl::StatusOr<RecordReader> Open(const std::string& path);
  RecordReader(RecordReader&&) noexcept;
  RecordReader& operator=(RecordReader&&) noexcept;
  ~RecordReader();

  // The next record, std::nullopt at a clean end of file, or DATA_LOSS naming the record index,
  // frame index and byte offset for a truncated record, a length above kMaxRecordBytes, a
  // checksum mismatch or an unknown type. After an error the reader stays at the error.
  absl::StatusOr<std::optional<Record>> Next();

 private:
  RecordReader() = default;
  struct State;
  std::unique_ptr<State> state_;
};

// Parses records from an in-memory buffer (used by the fuzz target and tests); same semantics.
// The parser does not own the bytes: they must outlive it (hence no temporary std::string).
class RecordParser {
 public:
  explicit RecordParser(std::string_view bytes);
  explicit RecordParser(std::string&& bytes) = delete;
  absl::StatusOr<std::optional<Record>> Next();

 private:
  std::string_view bytes_;
  std::size_t pos_ = 0;
  uint64_t record_index_ = 0;
  uint64_t frame_index_ = 0;
  bool checked_magic_ = false;
  absl::Status error_;
};

}  // namespace dog::io

#endif  // DOG_CORE_IO_RECORD_LOG_H_
