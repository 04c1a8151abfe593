#include "core/io/png_writer.h"

#include <zlib.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "opencv2/core.hpp"
#include "opencv2/imgcodecs.hpp"

namespace dog::io {
namespace {

using ::testing::HasSubstr;

// Pixels that exercise every PNG filter: noise, flat runs, gradients.
std::vector<std::uint8_t> TestPixels(int width, int height, int channels, std::size_t stride) {
  std::vector<std::uint8_t> pixels(stride * height, 0xEE);  // padding bytes must be ignored
  std::mt19937 rng(7);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width * channels; ++x) {
      std::uint8_t v = static_cast<std::uint8_t>(rng());
      if (y % 3 == 1) v = static_cast<std::uint8_t>(x * 3 + y);  // gradient rows
      if (y % 3 == 2 && x > width) v = 200;                      // flat runs
      pixels[y * stride + x] = v;
    }
  }
  return pixels;
}

cv::Mat Decode(const std::string& png) {
  const std::vector<std::uint8_t> bytes(png.begin(), png.end());
  return cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
}

std::uint32_t BigEndian32(const std::string& s, std::size_t at) {
  return (static_cast<std::uint32_t>(static_cast<std::uint8_t>(s[at])) << 24) |
         (static_cast<std::uint32_t>(static_cast<std::uint8_t>(s[at + 1])) << 16) |
         (static_cast<std::uint32_t>(static_cast<std::uint8_t>(s[at + 2])) << 8) |
         static_cast<std::uint32_t>(static_cast<std::uint8_t>(s[at + 3]));
}

TEST(PngWriterTest, AnIndependentDecoderReadsBackEveryPixel) {
  // OpenCV (libpng) decodes; gray comes back as is, colour as BGR(A).
  for (int channels : {1, 3, 4}) {
    for (ChannelOrder order : {ChannelOrder::kRgb, ChannelOrder::kBgr}) {
      const int width = 37, height = 23;
      const std::size_t stride = width * channels + 5;
      const auto pixels = TestPixels(width, height, channels, stride);
      auto png = EncodePng({pixels.data(), width, height, channels, stride, order});
      ASSERT_TRUE(png.ok()) << png.status();
      const cv::Mat back = Decode(*png);
      ASSERT_FALSE(back.empty()) << "channels " << channels;
      ASSERT_EQ(back.cols, width);
      ASSERT_EQ(back.rows, height);
      ASSERT_EQ(back.channels(), channels);
      ASSERT_EQ(back.depth(), CV_8U);
      for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
          for (int c = 0; c < channels; ++c) {
            // The decoded image is BGR(A); the source is in `order`.
            int src_c = c;
            if (channels >= 3 && c < 3 && order == ChannelOrder::kRgb) src_c = 2 - c;
            ASSERT_EQ(back.ptr<std::uint8_t>(y)[x * channels + c],
                      pixels[y * stride + x * channels + src_c])
                << "channels " << channels << " pixel (" << x << ", " << y << ") channel " << c;
          }
        }
      }
    }
  }
}

TEST(PngWriterTest, TheFileIsWellFormed) {
  const std::vector<std::uint8_t> pixels = {10, 20, 30, 40, 50, 60};
  auto png = EncodePng({pixels.data(), 2, 1, 3, 6, ChannelOrder::kRgb});
  ASSERT_TRUE(png.ok()) << png.status();
  ASSERT_EQ(png->substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(BigEndian32(*png, 8), 13u);  // IHDR length
  EXPECT_EQ(png->substr(12, 4), "IHDR");
  EXPECT_EQ(BigEndian32(*png, 16), 2u);  // width
  EXPECT_EQ(BigEndian32(*png, 20), 1u);  // height
  EXPECT_EQ((*png)[24], 8);              // bit depth
  EXPECT_EQ((*png)[25], 2);              // colour type RGB
  const uLong crc = crc32(0L, reinterpret_cast<const Bytef*>(png->data() + 12), 17);
  EXPECT_EQ(BigEndian32(*png, 29), static_cast<std::uint32_t>(crc));
  EXPECT_EQ(png->substr(png->size() - 12), std::string("\0\0\0\0IEND\xae\x42\x60\x82", 12));
}

TEST(PngWriterTest, FlatImagesCompressAndLevelsTradeSizeForSpeed) {
  std::vector<std::uint8_t> flat(300 * 200 * 3, 128);
  auto none = EncodePng({flat.data(), 300, 200, 3, 900, ChannelOrder::kBgr}, 0);
  auto best = EncodePng({flat.data(), 300, 200, 3, 900, ChannelOrder::kBgr}, 9);
  ASSERT_TRUE(none.ok() && best.ok());
  EXPECT_GT(none->size(), flat.size());  // stored: every byte plus the filter bytes
  EXPECT_LT(best->size(), 2000u);
  EXPECT_FALSE(Decode(*best).empty());
}

TEST(PngWriterTest, MalformedViewsAreRefusedNamingTheField) {
  const std::vector<std::uint8_t> p(64, 0);
  struct Case {
    PixelView view;
    int level;
    const char* message;
  } cases[] = {
      {{nullptr, 2, 2, 1, 2}, 6, "pixels is null"},
      {{p.data(), 0, 2, 1, 2}, 6, "width is 0; expected >= 1"},
      {{p.data(), 2, -1, 1, 2}, 6, "height is -1; expected >= 1"},
      {{p.data(), 2, 2, 2, 4}, 6, "channels is 2; expected 1 (gray), 3 or 4"},
      {{p.data(), 4, 2, 3, 11}, 6, "row_stride is 11; expected >= width * channels = 12"},
      {{p.data(), 2, 2, 1, 2}, 10, "compression_level is 10; expected 0..9"},
      {{p.data(), 1 << 16, 1 << 15, 1, 1 << 16}, 6, "size is 65536x32768x1"},
  };
  for (const Case& c : cases) {
    auto png = EncodePng(c.view, c.level);
    ASSERT_FALSE(png.ok()) << c.message;
    EXPECT_EQ(png.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(png.status().message(), HasSubstr(c.message));
  }
}

}  // namespace
}  // namespace dog::io
