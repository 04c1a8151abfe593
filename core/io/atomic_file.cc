#include "core/io/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"

namespace dog::io {
namespace {

constexpr std::size_t kWriteBufferBytes = 1 << 20;

absl::Status ErrnoError(int err, absl::string_view what, absl::string_view path) {
  return absl::ErrnoToStatus(err, absl::StrCat(what, " ", path));
}

std::string ParentDirectory(const std::string& path) {
  const std::size_t slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

// fsync of the directory makes the rename itself durable.
absl::Status SyncDirectory(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return ErrnoError(errno, "cannot open directory", dir);
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0 && err != EINVAL) return ErrnoError(err, "cannot fsync directory", dir);
  return absl::OkStatus();
}

}  // namespace

struct AtomicFile::State {
  std::string path;
  std::string partial_path;
  std::FILE* file = nullptr;  // owned; null once closed
  bool committed = false;
  absl::Status error;  // first failure; sticky
};

AtomicFile::AtomicFile(std::unique_ptr<State> state) : state_(std::move(state)) {}
AtomicFile::AtomicFile(AtomicFile&&) noexcept = default;

AtomicFile& AtomicFile::operator=(AtomicFile&& other) noexcept {
  if (this != &other) {
    Abandon();
    state_ = std::move(other.state_);
  }
  return *this;
}

AtomicFile::~AtomicFile() { Abandon(); }

void AtomicFile::Abandon() {
  if (state_ == nullptr || state_->committed) return;
  if (state_->file != nullptr) {
    std::fclose(state_->file);
    state_->file = nullptr;
  }
  std::remove(state_->partial_path.c_str());
}

absl::StatusOr<AtomicFile> AtomicFile::Create(const std::string& path) {
  if (path.empty()) return absl::InvalidArgumentError("output path is empty");
  auto state = std::make_unique<State>();
  state->path = path;
  state->partial_path = path + ".partial";
  state->file = std::fopen(state->partial_path.c_str(), "wbe");
  if (state->file == nullptr) {
    return ErrnoError(errno, "cannot create", state->partial_path);
  }
  std::setvbuf(state->file, nullptr, _IOFBF, kWriteBufferBytes);
  return AtomicFile(std::move(state));
}

absl::Status AtomicFile::Write(std::string_view bytes) {
  if (state_ == nullptr) return absl::FailedPreconditionError("write to a moved-from AtomicFile");
  if (!state_->error.ok()) return state_->error;
  if (state_->committed) {
    return absl::FailedPreconditionError(absl::StrCat("write after commit of ", state_->path));
  }
  if (bytes.empty()) return absl::OkStatus();
  if (std::fwrite(bytes.data(), 1, bytes.size(), state_->file) != bytes.size()) {
    state_->error = ErrnoError(errno, "write failed on", state_->partial_path);
  }
  return state_->error;
}

absl::Status AtomicFile::Commit() {
  if (state_ == nullptr) return absl::FailedPreconditionError("commit of a moved-from AtomicFile");
  if (!state_->error.ok()) return state_->error;
  if (state_->committed) {
    return absl::FailedPreconditionError(absl::StrCat("second commit of ", state_->path));
  }
  std::FILE* file = std::exchange(state_->file, nullptr);
  if (std::fflush(file) != 0) {
    state_->error = ErrnoError(errno, "flush failed on", state_->partial_path);
  } else if (::fsync(::fileno(file)) != 0) {
    state_->error = ErrnoError(errno, "fsync failed on", state_->partial_path);
  }
  if (std::fclose(file) != 0 && state_->error.ok()) {
    state_->error = ErrnoError(errno, "close failed on", state_->partial_path);
  }
  if (!state_->error.ok()) return state_->error;
  if (std::rename(state_->partial_path.c_str(), state_->path.c_str()) != 0) {
    state_->error = ErrnoError(errno, "cannot rename into place:", state_->path);
    return state_->error;
  }
  state_->committed = true;
  return SyncDirectory(ParentDirectory(state_->path));
}

const std::string& AtomicFile::path() const { return state_->path; }
const std::string& AtomicFile::partial_path() const { return state_->partial_path; }

absl::Status WriteFileAtomic(const std::string& path, std::string_view bytes) {
  absl::StatusOr<AtomicFile> file = AtomicFile::Create(path);
  if (!file.ok()) return file.status();
  if (absl::Status s = file->Write(bytes); !s.ok()) return s;
  return file->Commit();
}

}  // namespace dog::io
