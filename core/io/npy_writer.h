// NumPy .npy files, format version 1.0 (numpy.lib.format): magic "\x93NUMPY", version 1.0, u16
// LE header length, an ASCII dict header {'descr', 'fortran_order': False, 'shape'} padded with
// spaces and ended by '\n' so that the data starts at a multiple of 64 bytes, then the raw
// C-order (row-major) little-endian data. Files are written atomically (AtomicFile: temp file,
// fsync, rename). Stateless and thread-safe (distinct paths).
#ifndef DOG_CORE_IO_NPY_WRITER_H_
#define DOG_CORE_IO_NPY_WRITER_H_

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace dog::io {

enum class NpyDtype {
  kUint8,    // '|u1'
  kFloat16,  // '<f2', IEEE 754 binary16 bit patterns passed as uint16
  kFloat32,  // '<f4'
  kInt32,    // '<i4'
};

// The dtype descriptor, e.g. "<f4", and the size of one element in bytes.
std::string_view NpyDescr(NpyDtype dtype);
std::size_t NpyItemSize(NpyDtype dtype);

// The complete preamble (magic, version, header length, padded dict) of a v1.0 file; its size is
// a multiple of 64. INVALID_ARGUMENT for a negative dimension, an element count that overflows,
// or a header that does not fit v1.0 (65535 bytes).
absl::StatusOr<std::string> NpyPreamble(NpyDtype dtype, std::span<const int64_t> shape);

// Writes `data` (raw little-endian elements of `dtype`, C order) as `path`. An empty shape is a
// 0-d array (one element). INVALID_ARGUMENT when data.size() != product(shape) * item size;
// I/O failures carry the errno-derived code. On failure nothing appears at `path`.
absl::Status WriteNpy(const std::string& path, NpyDtype dtype, std::span<const int64_t> shape,
                      std::span<const std::byte> data);

// Typed conveniences.
absl::Status WriteNpy(const std::string& path, std::span<const int64_t> shape,
                      std::span<const uint8_t> data);
absl::Status WriteNpy(const std::string& path, std::span<const int64_t> shape,
                      std::span<const float> data);
absl::Status WriteNpy(const std::string& path, std::span<const int64_t> shape,
                      std::span<const int32_t> data);
// float16 stored as its IEEE binary16 bit patterns.
absl::Status WriteNpyFloat16(const std::string& path, std::span<const int64_t> shape,
                             std::span<const uint16_t> bits);

}  // namespace dog::io

#endif  // DOG_CORE_IO_NPY_WRITER_H_
