#include "core/io/record_framing.h"

#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <string>

#include "absl/strings/str_format.h"

namespace dog::io::internal {
namespace {

// Payloads are read (and the string grown) in chunks of at most this many bytes.
constexpr std::size_t kPayloadChunkBytes = 1u << 20;

uint32_t LoadLe32(const unsigned char* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
         (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}

// Reads until `n` bytes arrived or the source ended; returns the count read.
absl::StatusOr<std::size_t> ReadFully(ByteSource& source, char* dst, std::size_t n) {
  std::size_t got = 0;
  while (got < n) {
    absl::StatusOr<std::size_t> step = source.Read(dst + got, n - got);
    if (!step.ok()) return step.status();
    if (*step == 0) break;
    got += *step;
  }
  return got;
}

// Records `message` as the sticky DATA_LOSS error of the record starting at `record_offset`.
absl::Status Damage(DecoderState& state, uint64_t record_offset, const std::string& message) {
  state.error =
      absl::DataLossError(absl::StrFormat("record %d (frame %d) at byte %d: %s", state.record_index,
                                          state.frame_index, record_offset, message));
  return state.error;
}

void StoreLe32(uint32_t value, char* p) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<char>((value >> (8 * i)) & 0xffu);
}

}  // namespace

bool IsKnownRecordType(uint8_t type) {
  return type >= static_cast<uint8_t>(RecordType::kHeader) &&
         type <= static_cast<uint8_t>(RecordType::kResult);
}

uint32_t RecordChecksum(uint8_t type, std::string_view payload) {
  uLong crc = crc32(0L, Z_NULL, 0);
  crc = crc32(crc, &type, 1);
  // zlib takes uInt lengths; payloads are <= kMaxRecordBytes (256 MiB), but stay general.
  const auto* data = reinterpret_cast<const Bytef*>(payload.data());
  std::size_t left = payload.size();
  while (left > 0) {
    const auto step = static_cast<uInt>(std::min<std::size_t>(left, 1u << 30));
    crc = crc32(crc, data, step);
    data += step;
    left -= step;
  }
  return static_cast<uint32_t>(crc);
}

std::array<char, kRecordHeaderBytes> EncodeRecordHeader(uint8_t type, std::string_view payload) {
  std::array<char, kRecordHeaderBytes> header{};
  StoreLe32(static_cast<uint32_t>(payload.size()), header.data());
  StoreLe32(RecordChecksum(type, payload), header.data() + 4);
  header[8] = static_cast<char>(type);
  return header;
}

absl::StatusOr<std::size_t> BufferSource::Read(char* dst, std::size_t n) {
  const std::size_t count = std::min(n, bytes_.size() - std::min(pos_, bytes_.size()));
  if (count > 0) std::memcpy(dst, bytes_.data() + pos_, count);
  pos_ += count;
  return count;
}

absl::Status CheckMagic(ByteSource& source, DecoderState& state) {
  if (!state.error.ok()) return state.error;
  char magic[kRecordingMagic.size()];
  absl::StatusOr<std::size_t> got = ReadFully(source, magic, sizeof(magic));
  if (!got.ok()) return got.status();
  if (*got != sizeof(magic) || std::string_view(magic, sizeof(magic)) != kRecordingMagic) {
    state.error = absl::DataLossError(
        *got == sizeof(magic)
            ? std::string("not a .dogrec file (bad magic)")
            : absl::StrFormat("not a .dogrec file (bad magic): only %d bytes", *got));
    return state.error;
  }
  state.offset += sizeof(magic);
  state.checked_magic = true;
  return absl::OkStatus();
}

absl::StatusOr<std::optional<Record>> DecodeNext(ByteSource& source, DecoderState& state) {
  if (!state.error.ok()) return state.error;
  if (!state.checked_magic) {
    if (absl::Status status = CheckMagic(source, state); !status.ok()) return status;
  }
  const uint64_t record_offset = state.offset;

  unsigned char header[kRecordHeaderBytes];
  absl::StatusOr<std::size_t> got =
      ReadFully(source, reinterpret_cast<char*>(header), sizeof(header));
  if (!got.ok()) return got.status();
  if (*got == 0) return std::nullopt;  // clean end of data
  if (*got < sizeof(header)) {
    return Damage(
        state, record_offset,
        absl::StrFormat("truncated record header (%d of %d bytes)", *got, kRecordHeaderBytes));
  }
  const uint32_t length = LoadLe32(header);
  const uint32_t stored_crc = LoadLe32(header + 4);
  const uint8_t type = header[8];
  if (length > kMaxRecordBytes) {
    return Damage(
        state, record_offset,
        absl::StrFormat("length %d exceeds the limit of %d bytes", length, kMaxRecordBytes));
  }

  std::string payload;
  std::size_t have = 0;
  while (have < length) {
    const std::size_t want = std::min<std::size_t>(length - have, kPayloadChunkBytes);
    payload.resize(have + want);
    absl::StatusOr<std::size_t> step = ReadFully(source, payload.data() + have, want);
    if (!step.ok()) return step.status();
    have += *step;
    if (*step < want) {
      return Damage(state, record_offset,
                    absl::StrFormat("truncated payload (%d of %d bytes)", have, length));
    }
  }

  const uint32_t computed_crc = RecordChecksum(type, payload);
  if (computed_crc != stored_crc) {
    return Damage(state, record_offset,
                  absl::StrFormat("checksum mismatch (stored 0x%08x, computed 0x%08x)", stored_crc,
                                  computed_crc));
  }
  if (!IsKnownRecordType(type)) {
    return Damage(state, record_offset, absl::StrFormat("unknown record type %d", type));
  }

  Record record;
  record.type = static_cast<RecordType>(type);
  record.payload = std::move(payload);
  record.record_index = state.record_index;
  record.frame_index = state.frame_index;
  record.byte_offset = record_offset;
  state.offset = record_offset + sizeof(header) + length;
  ++state.record_index;
  if (record.type == RecordType::kGrid) ++state.frame_index;
  return record;
}

}  // namespace dog::io::internal
