// The one implementation of .dogrec framing: record header encoding and checksum (RecordWriter),
// and decoding shared by RecordReader (file) and RecordParser (buffer): magic check, header
// decoding, length limit, CRC and type checks, and the DATA_LOSS messages. Internal to core/io;
// the public API is record_log.h.
#ifndef DOG_CORE_IO_RECORD_FRAMING_H_
#define DOG_CORE_IO_RECORD_FRAMING_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/io/record_log.h"

namespace dog::io::internal {

// Size of the per-record framing: u32 length, u32 CRC, u8 type.
inline constexpr std::size_t kRecordHeaderBytes = 9;

// CRC-32 (zlib polynomial) of the type byte followed by the payload.
uint32_t RecordChecksum(uint8_t type, std::string_view payload);

// The 9 framing bytes that precede `payload` on disk. The caller ensures
// payload.size() <= kMaxRecordBytes.
std::array<char, kRecordHeaderBytes> EncodeRecordHeader(uint8_t type, std::string_view payload);

// True for the values of RecordType.
bool IsKnownRecordType(uint8_t type);

// Where a sequential decoder stands. `offset` is the byte offset of the next unread byte.
struct DecoderState {
  uint64_t offset = 0;
  uint64_t record_index = 0;
  uint64_t frame_index = 0;
  bool checked_magic = false;
  absl::Status error;  // sticky: once set, every later call returns it
};

// A sequential byte source. Read copies up to `n` bytes into `dst` and returns how many it
// copied; fewer than `n` only at the end of the data. A non-OK status is an I/O failure (not
// corruption) and is returned to the caller as is.
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  virtual absl::StatusOr<std::size_t> Read(char* dst, std::size_t n) = 0;
};

// Reads and checks the 8-byte magic (DATA_LOSS "not a .dogrec file (bad magic)" when wrong or
// short). Sets state.checked_magic and advances state.offset on success; records the error in
// state.error otherwise.
absl::Status CheckMagic(ByteSource& source, DecoderState& state);

// Decodes the next record (checking the magic first when not done yet): a Record, nullopt at a
// clean end of data (no byte after the last record), or DATA_LOSS naming record index, frame
// index and byte offset. Payloads are read in bounded chunks, so a length field that claims more
// than the data holds never allocates more than the data plus one chunk; a length above
// kMaxRecordBytes is rejected before any payload allocation.
absl::StatusOr<std::optional<Record>> DecodeNext(ByteSource& source, DecoderState& state);

// Byte source over memory (used by RecordParser); starts at `offset`.
class BufferSource final : public ByteSource {
 public:
  BufferSource(std::string_view bytes, std::size_t offset) : bytes_(bytes), pos_(offset) {}
  absl::StatusOr<std::size_t> Read(char* dst, std::size_t n) override;

 private:
  std::string_view bytes_;
  std::size_t pos_;
};

}  // namespace dog::io::internal

#endif  // DOG_CORE_IO_RECORD_FRAMING_H_
