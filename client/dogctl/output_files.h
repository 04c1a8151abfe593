// Small helpers for the files dogctl writes: whole files written atomically (core/io
// AtomicFile: temp file, fsync, rename), output directories, and an NPY array streamed frame by
// frame into an atomic file (the shape, and so the header, is known before the first frame).
#ifndef DOG_CLIENT_DOGCTL_OUTPUT_FILES_H_
#define DOG_CLIENT_DOGCTL_OUTPUT_FILES_H_

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/io/atomic_file.h"
#include "core/io/npy_writer.h"

namespace dog::dogctl {

// Creates `dir` and its parents when missing; errors name the directory.
absl::Status EnsureDirectory(const std::string& dir);

// "dir/name" (no doubled separator).
std::string JoinPath(const std::string& dir, const std::string& name);

// `value` as the double with the shortest decimal form that reads back as the same float
// (0.7f -> 0.7, not 0.699999988), for JSON output.
double ShortestDouble(float value);

// Splits the arguments of a subcommand with a variable number of positional arguments: every
// argument that is not a flag, and not the value of a flag, is a positional one. A flag takes the
// next argument as its value unless it is written --name=value or is one of `bool_flags`.
struct SplitArgs {
  std::vector<std::string> flags;
  std::vector<std::string> positionals;
};
SplitArgs SplitPositionals(std::span<const std::string> args,
                           std::span<const std::string_view> bool_flags);

// The file name without directories and without its last extension ("a/b/x.dogrec" -> "x").
std::string FileStem(const std::string& path);

// An NPY array of `shape` written in C order in slices: Append() takes the next bytes, Close()
// checks that exactly product(shape) elements arrived and renames the file into place.
class NpyStream {
 public:
  static absl::StatusOr<NpyStream> Create(const std::string& path, io::NpyDtype dtype,
                                          std::vector<int64_t> shape);
  absl::Status Append(std::span<const std::byte> bytes);
  absl::Status Close();

 private:
  NpyStream(io::AtomicFile file, uint64_t expected_bytes)
      : file_(std::move(file)), expected_bytes_(expected_bytes) {}
  io::AtomicFile file_;
  uint64_t expected_bytes_;
  uint64_t written_ = 0;
};

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_OUTPUT_FILES_H_
