// A file that appears at its final path only when complete: bytes go to "<path>.partial", and
// Commit() flushes, fsyncs, renames it onto `path` and fsyncs the directory. Destroying an
// uncommitted AtomicFile removes the partial file. Not thread-safe; two AtomicFiles for the same
// path at the same time are not supported (they share the partial name).
#ifndef DOG_CORE_IO_ATOMIC_FILE_H_
#define DOG_CORE_IO_ATOMIC_FILE_H_

#include <cstdio>
#include <memory>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace dog::io {

class AtomicFile {
 public:
  // Creates (truncates) "<path>.partial". Errors carry the errno-derived code and the path.
  static absl::StatusOr<AtomicFile> Create(const std::string& path);
  AtomicFile(AtomicFile&&) noexcept;
  AtomicFile& operator=(AtomicFile&&) noexcept;
  ~AtomicFile();

  // Buffered write. After any failed Write or Commit the file is unusable: every later call
  // returns that first error and the partial file is removed on destruction.
  absl::Status Write(std::string_view bytes);
  // Makes the file visible at `path` (replacing an existing file). FAILED_PRECONDITION after a
  // previous Commit, on a moved-from object, or after an earlier error.
  absl::Status Commit();

  const std::string& path() const;
  const std::string& partial_path() const;

 private:
  struct State;
  explicit AtomicFile(std::unique_ptr<State> state);
  void Abandon();
  std::unique_ptr<State> state_;
};

// Writes `bytes` to `path` through an AtomicFile: the file at `path` is either the old one or
// all of `bytes`. Errors as for AtomicFile.
absl::Status WriteFileAtomic(const std::string& path, std::string_view bytes);

}  // namespace dog::io

#endif  // DOG_CORE_IO_ATOMIC_FILE_H_
