// A memory file shared by two processes on one host: a sealed memfd, mapped read-write. The
// client side creates one (Create); the server opens one a client created, by path (Open). The
// file must carry F_SEAL_SHRINK, so it can never become shorter than the mapping: reads and
// writes within bytes() never fault (SIGBUS), whatever the other process does. The other
// process may still write the bytes at any time; what they mean is the two sides' agreement.
// Movable, not copyable; the mapping and the descriptor are released on destruction. bytes() may
// be read and written from any thread; the object itself is not synchronised.
#ifndef DOG_CORE_IO_SHARED_MEMORY_H_
#define DOG_CORE_IO_SHARED_MEMORY_H_

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"

namespace dog::io {

class SharedMemoryFile {
 public:
  // A new memfd of `size` bytes (> 0), zero-filled and sealed against shrinking and growing.
  // `debug_name` shows in /proc/<pid>/maps. path() names it for another process of this host.
  static absl::StatusOr<SharedMemoryFile> Create(std::string_view debug_name, uint64_t size);

  // Maps the first `size` bytes (> 0) of the sealed memfd at `path` (typically
  // /proc/<pid>/fd/<fd> of the process that created it). Errors name the path:
  //   NOT_FOUND / PERMISSION_DENIED  the file cannot be opened read-write;
  //   FAILED_PRECONDITION            not a memfd, or it lacks F_SEAL_SHRINK;
  //   INVALID_ARGUMENT               size is 0 or larger than the file.
  static absl::StatusOr<SharedMemoryFile> Open(const std::string& path, uint64_t size);

  SharedMemoryFile(SharedMemoryFile&& other) noexcept;
  SharedMemoryFile& operator=(SharedMemoryFile&& other) noexcept;
  SharedMemoryFile(const SharedMemoryFile&) = delete;
  SharedMemoryFile& operator=(const SharedMemoryFile&) = delete;
  ~SharedMemoryFile();

  // The mapped bytes (writable through a const object: the mapping is shared, not owned data).
  std::span<std::byte> bytes() const { return {static_cast<std::byte*>(address_), size_}; }
  uint64_t size() const { return size_; }
  // "/proc/<pid>/fd/<fd>" of this process' descriptor.
  std::string path() const;

 private:
  SharedMemoryFile(int fd, void* address, uint64_t size)
      : fd_(fd), address_(address), size_(size) {}
  void Release();

  int fd_ = -1;
  void* address_ = nullptr;
  uint64_t size_ = 0;
};

}  // namespace dog::io

#endif  // DOG_CORE_IO_SHARED_MEMORY_H_
