#include "tests/core/engine/npy.h"

#include <cstring>
#include <fstream>
#include <iterator>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"

namespace dog::engine::testing {

absl::StatusOr<NpyArray> ReadNpy(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open ", path));
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.size() < 10 || bytes.compare(0, 6, "\x93NUMPY") != 0) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": not an npy file"));
  }
  const int major = static_cast<unsigned char>(bytes[6]);
  std::size_t header_len, header_start;
  if (major == 1) {
    header_len = static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8);
    header_start = 10;
  } else {
    uint32_t len;
    std::memcpy(&len, bytes.data() + 8, 4);
    header_len = len;
    header_start = 12;
  }
  if (header_start + header_len > bytes.size()) return absl::InvalidArgumentError("truncated");
  const std::string header = bytes.substr(header_start, header_len);
  if (header.find("'descr': '<f4'") == std::string::npos ||
      header.find("'fortran_order': False") == std::string::npos) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": expected C-order <f4, got ", header));
  }
  const auto open = header.find("'shape': (");
  const auto close = header.find(')', open);
  NpyArray out;
  int64_t count = 1;
  for (absl::string_view d :
       absl::StrSplit(header.substr(open + 10, close - open - 10), ',', absl::SkipWhitespace())) {
    int64_t v;
    if (!absl::SimpleAtoi(absl::StripAsciiWhitespace(d), &v)) {
      return absl::InvalidArgumentError("bad shape");
    }
    out.shape.push_back(v);
    count *= v;
  }
  const std::size_t data_start = header_start + header_len;
  if (bytes.size() - data_start != static_cast<std::size_t>(count) * 4) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": size does not match the shape"));
  }
  out.data.resize(count);
  std::memcpy(out.data.data(), bytes.data() + data_start, count * 4);
  return out;
}

std::string FixturePath(const std::string& relative) {
  return absl::StrCat("tests/fixtures/models/", relative);
}

}  // namespace dog::engine::testing
