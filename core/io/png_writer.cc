#include "core/io/png_writer.h"

#include <zlib.h>

#include <array>
#include <cstdlib>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"

namespace dog::io {
namespace {

// Larger images are refused rather than risking size arithmetic near the limits of zlib's uLong.
constexpr std::size_t kMaxRawBytes = std::size_t{1} << 30;

void AppendBigEndian32(std::string& out, std::uint32_t v) {
  out.push_back(static_cast<char>(v >> 24));
  out.push_back(static_cast<char>(v >> 16));
  out.push_back(static_cast<char>(v >> 8));
  out.push_back(static_cast<char>(v));
}

void AppendChunk(std::string& out, absl::string_view type, absl::string_view data) {
  AppendBigEndian32(out, static_cast<std::uint32_t>(data.size()));
  const std::size_t start = out.size();
  out.append(type.data(), type.size());
  out.append(data.data(), data.size());
  const uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(out.data() + start),
                          static_cast<uInt>(out.size() - start));
  AppendBigEndian32(out, static_cast<std::uint32_t>(crc));
}

int Paeth(int a, int b, int c) {
  const int p = a + b - c;
  const int pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  if (pa <= pb && pa <= pc) return a;
  return pb <= pc ? b : c;
}

// One row in PNG channel order (RGB/RGBA), converted from the caller's order.
void CopyRow(const PixelView& image, int y, std::uint8_t* row) {
  const std::uint8_t* src = image.pixels + static_cast<std::size_t>(y) * image.row_stride;
  const int n = image.width * image.channels;
  if (image.channels < 3 || image.order == ChannelOrder::kRgb) {
    std::copy(src, src + n, row);
    return;
  }
  for (int x = 0; x < n; x += image.channels) {
    row[x] = src[x + 2];
    row[x + 1] = src[x + 1];
    row[x + 2] = src[x];
    if (image.channels == 4) row[x + 3] = src[x + 3];
  }
}

// Appends the filter byte and the filtered row; the filter (PNG types 0-4) is the one whose
// output has the smallest sum of absolute values as signed bytes (the PNG specification's
// recommended heuristic).
void AppendFilteredRow(const std::vector<std::uint8_t>& row, const std::vector<std::uint8_t>& up,
                       int bpp, std::array<std::vector<std::uint8_t>, 5>& scratch,
                       std::vector<std::uint8_t>& out) {
  const int n = static_cast<int>(row.size());
  int best = 0;
  long best_cost = -1;
  for (int f = 0; f < 5; ++f) {
    std::vector<std::uint8_t>& dst = scratch[f];
    long cost = 0;
    for (int i = 0; i < n; ++i) {
      const int a = i >= bpp ? row[i - bpp] : 0;
      const int b = up[i];
      const int c = i >= bpp ? up[i - bpp] : 0;
      int predicted = 0;
      switch (f) {
        case 1:
          predicted = a;
          break;
        case 2:
          predicted = b;
          break;
        case 3:
          predicted = (a + b) / 2;
          break;
        case 4:
          predicted = Paeth(a, b, c);
          break;
        default:
          break;
      }
      dst[i] = static_cast<std::uint8_t>(row[i] - predicted);
      cost += std::abs(static_cast<int>(static_cast<std::int8_t>(dst[i])));
    }
    if (best_cost < 0 || cost < best_cost) {
      best_cost = cost;
      best = f;
    }
  }
  out.push_back(static_cast<std::uint8_t>(best));
  out.insert(out.end(), scratch[best].begin(), scratch[best].end());
}

absl::Status Invalid(absl::string_view field, absl::string_view value, absl::string_view expected) {
  return absl::InvalidArgumentError(
      absl::StrCat("PNG image: ", field, " is ", value, "; expected ", expected));
}

}  // namespace

absl::StatusOr<std::string> EncodePng(const PixelView& image, int compression_level) {
  if (image.pixels == nullptr) return Invalid("pixels", "null", "an image buffer");
  if (image.width < 1) return Invalid("width", absl::StrCat(image.width), ">= 1");
  if (image.height < 1) return Invalid("height", absl::StrCat(image.height), ">= 1");
  if (image.channels != 1 && image.channels != 3 && image.channels != 4) {
    return Invalid("channels", absl::StrCat(image.channels), "1 (gray), 3 or 4");
  }
  const std::size_t row_bytes = static_cast<std::size_t>(image.width) * image.channels;
  if (image.row_stride < row_bytes) {
    return Invalid("row_stride", absl::StrCat(image.row_stride),
                   absl::StrCat(">= width * channels = ", row_bytes));
  }
  if ((row_bytes + 1) * static_cast<std::size_t>(image.height) > kMaxRawBytes) {
    return Invalid("size", absl::StrCat(image.width, "x", image.height, "x", image.channels),
                   absl::StrCat("at most ", kMaxRawBytes, " bytes of pixels"));
  }
  if (compression_level < 0 || compression_level > 9) {
    return Invalid("compression_level", absl::StrCat(compression_level), "0..9");
  }

  std::vector<std::uint8_t> filtered;
  filtered.reserve((row_bytes + 1) * image.height);
  std::vector<std::uint8_t> row(row_bytes), up(row_bytes, 0);
  std::array<std::vector<std::uint8_t>, 5> scratch;
  for (auto& s : scratch) s.resize(row_bytes);
  for (int y = 0; y < image.height; ++y) {
    CopyRow(image, y, row.data());
    AppendFilteredRow(row, up, image.channels, scratch, filtered);
    row.swap(up);
  }
  uLongf deflated_size = compressBound(static_cast<uLong>(filtered.size()));
  std::string deflated(deflated_size, '\0');
  const int rc = compress2(reinterpret_cast<Bytef*>(deflated.data()), &deflated_size,
                           filtered.data(), static_cast<uLong>(filtered.size()), compression_level);
  if (rc != Z_OK)
    return absl::InternalError(absl::StrCat("PNG image: zlib compress2 failed (", rc, ")"));
  deflated.resize(deflated_size);

  std::string header;
  AppendBigEndian32(header, static_cast<std::uint32_t>(image.width));
  AppendBigEndian32(header, static_cast<std::uint32_t>(image.height));
  const char color_type = image.channels == 1 ? 0 : image.channels == 3 ? 2 : 6;
  header += std::string{'\x08', color_type, '\0', '\0',
                        '\0'};  // depth, colour, zlib, filter, no interlace

  std::string png("\x89PNG\r\n\x1a\n", 8);
  AppendChunk(png, "IHDR", header);
  AppendChunk(png, "IDAT", deflated);
  AppendChunk(png, "IEND", "");
  return png;
}

}  // namespace dog::io
