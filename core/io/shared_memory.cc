#include "core/io/shared_memory.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace dog::io {
namespace {

std::string ErrnoText(int error) { return std::strerror(error); }

// Maps `size` bytes of `fd` shared and read-write; closes `fd` on failure.
absl::StatusOr<void*> MapOrClose(int fd, uint64_t size, std::string_view what) {
  void* address = mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  if (address == MAP_FAILED) {
    const int error = errno;
    close(fd);
    return absl::FailedPreconditionError(absl::StrCat(std::string(what), ": cannot map ", size,
                                                      " bytes read-write: ", ErrnoText(error)));
  }
  return address;
}

}  // namespace

absl::StatusOr<SharedMemoryFile> SharedMemoryFile::Create(std::string_view debug_name,
                                                          uint64_t size) {
  if (size == 0) return absl::InvalidArgumentError("shared memory: size must be > 0");
  const std::string name(debug_name);
  const int fd = memfd_create(name.c_str(), MFD_CLOEXEC | MFD_ALLOW_SEALING);
  if (fd < 0) {
    return absl::InternalError(absl::StrCat("memfd_create(", name, "): ", ErrnoText(errno)));
  }
  if (ftruncate(fd, static_cast<off_t>(size)) != 0 ||
      fcntl(fd, F_ADD_SEALS, F_SEAL_SHRINK | F_SEAL_GROW | F_SEAL_SEAL) != 0) {
    const int error = errno;
    close(fd);
    return absl::ResourceExhaustedError(absl::StrCat("memfd ", name, ": cannot size and seal ",
                                                     size, " bytes: ", ErrnoText(error)));
  }
  absl::StatusOr<void*> address = MapOrClose(fd, size, absl::StrCat("memfd ", name));
  if (!address.ok()) return address.status();
  return SharedMemoryFile(fd, *address, size);
}

absl::StatusOr<SharedMemoryFile> SharedMemoryFile::Open(const std::string& path, uint64_t size) {
  if (size == 0) return absl::InvalidArgumentError("byte_size: expected a value > 0, got 0");
  const int fd = open(path.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) {
    const int error = errno;
    const std::string message =
        absl::StrCat("path: cannot open '", path, "' read-write: ", ErrnoText(error));
    if (error == ENOENT) return absl::NotFoundError(message);
    if (error == EACCES || error == EPERM) return absl::PermissionDeniedError(message);
    return absl::FailedPreconditionError(message);
  }
  const int seals = fcntl(fd, F_GET_SEALS);
  struct stat st {};
  if (seals < 0 || fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    close(fd);
    return absl::FailedPreconditionError(absl::StrCat(
        "path: '", path, "' is not a memfd (create it with memfd_create and MFD_ALLOW_SEALING)"));
  }
  if ((seals & F_SEAL_SHRINK) == 0) {
    close(fd);
    return absl::FailedPreconditionError(
        absl::StrCat("path: '", path,
                     "' can shrink under the server's mapping; seal it first with "
                     "fcntl(fd, F_ADD_SEALS, F_SEAL_SHRINK)"));
  }
  if (size > static_cast<uint64_t>(st.st_size)) {
    close(fd);
    return absl::InvalidArgumentError(absl::StrCat("byte_size: expected at most ", st.st_size,
                                                   " (the size of '", path, "'), got ", size));
  }
  absl::StatusOr<void*> address = MapOrClose(fd, size, absl::StrCat("path: '", path, "'"));
  if (!address.ok()) return address.status();
  return SharedMemoryFile(fd, *address, size);
}

SharedMemoryFile::SharedMemoryFile(SharedMemoryFile&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      address_(std::exchange(other.address_, nullptr)),
      size_(std::exchange(other.size_, 0)) {}

SharedMemoryFile& SharedMemoryFile::operator=(SharedMemoryFile&& other) noexcept {
  if (this != &other) {
    Release();
    fd_ = std::exchange(other.fd_, -1);
    address_ = std::exchange(other.address_, nullptr);
    size_ = std::exchange(other.size_, 0);
  }
  return *this;
}

SharedMemoryFile::~SharedMemoryFile() { Release(); }

void SharedMemoryFile::Release() {
  if (address_ != nullptr) munmap(address_, size_);
  if (fd_ >= 0) close(fd_);
  address_ = nullptr;
  fd_ = -1;
  size_ = 0;
}

std::string SharedMemoryFile::path() const { return absl::StrCat("/proc/", getpid(), "/fd/", fd_); }

}  // namespace dog::io
