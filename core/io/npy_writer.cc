#include "core/io/npy_writer.h"

#include <bit>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/io/atomic_file.h"

namespace dog::io {
namespace {

// Raw memory is written as is; the format requires little-endian for the multi-byte dtypes.
static_assert(std::endian::native == std::endian::little,
              "npy_writer writes host memory as little-endian data");

constexpr std::string_view kNpyMagic{"\x93NUMPY", 6};
constexpr std::size_t kPreambleFixedBytes = kNpyMagic.size() + 2 + 2;  // magic, version, u16 len
constexpr std::size_t kAlignment = 64;

// Element count of `shape`, or an error on a negative dimension or overflow.
absl::StatusOr<uint64_t> ElementCount(std::span<const int64_t> shape, std::size_t item_size) {
  uint64_t count = 1;
  const uint64_t limit = std::numeric_limits<uint64_t>::max() / item_size;
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (shape[i] < 0) {
      return absl::InvalidArgumentError(
          absl::StrFormat("npy shape[%d] is %d, expected >= 0", i, shape[i]));
    }
    const auto dim = static_cast<uint64_t>(shape[i]);
    if (dim != 0 && count > limit / dim) {
      return absl::InvalidArgumentError("npy shape has too many elements");
    }
    count *= dim;
  }
  return count;
}

template <typename T>
std::span<const std::byte> Bytes(std::span<const T> data) {
  return std::as_bytes(data);
}

}  // namespace

std::string_view NpyDescr(NpyDtype dtype) {
  switch (dtype) {
    case NpyDtype::kUint8:
      return "|u1";
    case NpyDtype::kFloat16:
      return "<f2";
    case NpyDtype::kFloat32:
      return "<f4";
    case NpyDtype::kInt32:
      return "<i4";
  }
  return "";
}

std::size_t NpyItemSize(NpyDtype dtype) {
  switch (dtype) {
    case NpyDtype::kUint8:
      return 1;
    case NpyDtype::kFloat16:
      return 2;
    case NpyDtype::kFloat32:
    case NpyDtype::kInt32:
      return 4;
  }
  return 0;
}

absl::StatusOr<std::string> NpyPreamble(NpyDtype dtype, std::span<const int64_t> shape) {
  if (NpyItemSize(dtype) == 0) return absl::InvalidArgumentError("unknown npy dtype");
  if (absl::StatusOr<uint64_t> count = ElementCount(shape, NpyItemSize(dtype)); !count.ok()) {
    return count.status();
  }
  std::string shape_text = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    absl::StrAppend(&shape_text, shape[i], shape.size() == 1 ? "," : "",
                    i + 1 < shape.size() ? ", " : "");
  }
  shape_text += ")";
  std::string dict = absl::StrCat("{'descr': '", std::string(NpyDescr(dtype)),
                                  "', 'fortran_order': False, 'shape': ", shape_text, ", }");
  // Pad with spaces and end with '\n' so that the data offset is a multiple of 64.
  const std::size_t unpadded = kPreambleFixedBytes + dict.size() + 1;
  const std::size_t padded = (unpadded + kAlignment - 1) / kAlignment * kAlignment;
  dict.append(padded - unpadded, ' ');
  dict.push_back('\n');
  const std::size_t header_len = dict.size();
  if (header_len > std::numeric_limits<uint16_t>::max()) {
    return absl::InvalidArgumentError(
        absl::StrFormat("npy header of %d bytes does not fit format 1.0", header_len));
  }
  std::string preamble(kNpyMagic.data(), kNpyMagic.size());
  preamble.push_back('\x01');  // major version
  preamble.push_back('\x00');  // minor version
  preamble.push_back(static_cast<char>(header_len & 0xff));
  preamble.push_back(static_cast<char>(header_len >> 8));
  preamble += dict;
  return preamble;
}

absl::Status WriteNpy(const std::string& path, NpyDtype dtype, std::span<const int64_t> shape,
                      std::span<const std::byte> data) {
  absl::StatusOr<std::string> preamble = NpyPreamble(dtype, shape);
  if (!preamble.ok()) return preamble.status();
  const uint64_t count = *ElementCount(shape, NpyItemSize(dtype));
  if (data.size() / NpyItemSize(dtype) != count || data.size() % NpyItemSize(dtype) != 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("npy data has %d bytes, expected %d (%d elements of %s)", data.size(),
                        count * NpyItemSize(dtype), count, std::string(NpyDescr(dtype))));
  }
  absl::StatusOr<AtomicFile> file = AtomicFile::Create(path);
  if (!file.ok()) return file.status();
  if (absl::Status status = file->Write(*preamble); !status.ok()) return status;
  const std::string_view raw(reinterpret_cast<const char*>(data.data()), data.size());
  if (absl::Status status = file->Write(raw); !status.ok()) return status;
  return file->Commit();
}

absl::Status WriteNpy(const std::string& path, std::span<const int64_t> shape,
                      std::span<const uint8_t> data) {
  return WriteNpy(path, NpyDtype::kUint8, shape, Bytes(data));
}

absl::Status WriteNpy(const std::string& path, std::span<const int64_t> shape,
                      std::span<const float> data) {
  return WriteNpy(path, NpyDtype::kFloat32, shape, Bytes(data));
}

absl::Status WriteNpy(const std::string& path, std::span<const int64_t> shape,
                      std::span<const int32_t> data) {
  return WriteNpy(path, NpyDtype::kInt32, shape, Bytes(data));
}

absl::Status WriteNpyFloat16(const std::string& path, std::span<const int64_t> shape,
                             std::span<const uint16_t> bits) {
  return WriteNpy(path, NpyDtype::kFloat16, shape, Bytes(bits));
}

}  // namespace dog::io
