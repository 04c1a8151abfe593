// PNG encoding of 8-bit images (gray, RGB, RGBA) with zlib alone: the renders, plots and label
// images of dogctl and dogsim are written without an image-codec library (OpenCV's imgcodecs
// pulls in GDAL, codecs and their dependencies, well over a hundred shared libraries).
#ifndef DOG_CORE_IO_PNG_WRITER_H_
#define DOG_CORE_IO_PNG_WRITER_H_

#include <cstddef>
#include <cstdint>
#include <string>

#include "absl/status/statusor.h"

namespace dog::io {

// Byte order of the colour channels in the caller's pixels. OpenCV images are BGR(A).
enum class ChannelOrder { kRgb, kBgr };

// A view of 8-bit pixels; not owned. Row r starts at pixels + r * row_stride (bytes, at least
// width * channels).
struct PixelView {
  const std::uint8_t* pixels = nullptr;
  int width = 0;
  int height = 0;
  int channels = 0;  // 1 gray, 3 colour, 4 colour + alpha
  std::size_t row_stride = 0;
  ChannelOrder order = ChannelOrder::kRgb;
};

// The PNG file bytes of `image`: 8 bits per channel, not interlaced, each row filtered with the
// PNG filter that minimises its sum of absolute values, deflated at `compression_level`
// (0 none ... 9 smallest). INVALID_ARGUMENT names the field when the view is empty or
// malformed (sizes, channels, stride, level); INTERNAL when zlib fails.
absl::StatusOr<std::string> EncodePng(const PixelView& image, int compression_level = 6);

}  // namespace dog::io

#endif  // DOG_CORE_IO_PNG_WRITER_H_
