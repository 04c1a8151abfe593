#include "core/io/record_log.h"

#include <cerrno>
#include <cstdio>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/io/atomic_file.h"
#include "core/io/record_framing.h"

namespace dog::io {

// ---------------------------------------------------------------------------------------------
// RecordWriter

struct RecordWriter::State {
  AtomicFile file;
};

RecordWriter::RecordWriter(RecordWriter&&) noexcept = default;
RecordWriter& RecordWriter::operator=(RecordWriter&&) noexcept = default;
RecordWriter::~RecordWriter() = default;  // AtomicFile removes an uncommitted partial file

absl::StatusOr<RecordWriter> RecordWriter::Create(const std::string& path) {
  absl::StatusOr<AtomicFile> file = AtomicFile::Create(path);
  if (!file.ok()) return file.status();
  if (absl::Status status = file->Write(kRecordingMagic); !status.ok()) return status;
  RecordWriter writer;
  writer.state_ = std::make_unique<State>(State{std::move(*file)});
  return writer;
}

absl::Status RecordWriter::Append(RecordType type, std::string_view payload) {
  if (state_ == nullptr)
    return absl::FailedPreconditionError("append to a moved-from RecordWriter");
  const auto type_byte = static_cast<uint8_t>(type);
  if (!internal::IsKnownRecordType(type_byte)) {
    return absl::InvalidArgumentError(absl::StrFormat("unknown record type %d", type_byte));
  }
  if (payload.size() > kMaxRecordBytes) {
    return absl::InvalidArgumentError(
        absl::StrFormat("record payload of %d bytes exceeds the limit of %d bytes", payload.size(),
                        kMaxRecordBytes));
  }
  const auto header = internal::EncodeRecordHeader(type_byte, payload);
  if (absl::Status status = state_->file.Write({header.data(), header.size()}); !status.ok()) {
    return status;
  }
  return state_->file.Write(payload);
}

absl::Status RecordWriter::Close() {
  if (state_ == nullptr) return absl::FailedPreconditionError("close of a moved-from RecordWriter");
  return state_->file.Commit();
}

// ---------------------------------------------------------------------------------------------
// RecordReader

namespace {

struct FileCloser {
  void operator()(std::FILE* file) const { std::fclose(file); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

class FileSource final : public internal::ByteSource {
 public:
  FileSource(FilePtr file, std::string path) : file_(std::move(file)), path_(std::move(path)) {}
  absl::StatusOr<std::size_t> Read(char* dst, std::size_t n) override {
    const std::size_t got = std::fread(dst, 1, n, file_.get());
    if (got < n && std::ferror(file_.get())) {
      return absl::ErrnoToStatus(errno, absl::StrCat("read failed on ", path_));
    }
    return got;
  }

 private:
  FilePtr file_;
  std::string path_;
};

}  // namespace

struct RecordReader::State {
  FileSource source;
  internal::DecoderState decoder;
};

RecordReader::RecordReader(RecordReader&&) noexcept = default;
RecordReader& RecordReader::operator=(RecordReader&&) noexcept = default;
RecordReader::~RecordReader() = default;

absl::StatusOr<RecordReader> RecordReader::Open(const std::string& path) {
  FilePtr file(std::fopen(path.c_str(), "rbe"));
  if (file == nullptr) return absl::ErrnoToStatus(errno, absl::StrCat("cannot open ", path));
  RecordReader reader;
  reader.state_ = std::make_unique<State>(State{FileSource(std::move(file), path), {}});
  absl::Status magic = internal::CheckMagic(reader.state_->source, reader.state_->decoder);
  if (!magic.ok()) {
    return absl::Status(magic.code(), absl::StrCat(path, ": ", magic.message()));
  }
  return reader;
}

absl::StatusOr<std::optional<Record>> RecordReader::Next() {
  if (state_ == nullptr)
    return absl::FailedPreconditionError("read from a moved-from RecordReader");
  return internal::DecodeNext(state_->source, state_->decoder);
}

// ---------------------------------------------------------------------------------------------
// RecordParser

RecordParser::RecordParser(std::string_view bytes) : bytes_(bytes) {}

absl::StatusOr<std::optional<Record>> RecordParser::Next() {
  internal::DecoderState state{pos_, record_index_, frame_index_, checked_magic_, error_};
  internal::BufferSource source(bytes_, pos_);
  absl::StatusOr<std::optional<Record>> result = internal::DecodeNext(source, state);
  pos_ = static_cast<std::size_t>(state.offset);
  record_index_ = state.record_index;
  frame_index_ = state.frame_index;
  checked_magic_ = state.checked_magic;
  error_ = std::move(state.error);
  return result;
}

}  // namespace dog::io
