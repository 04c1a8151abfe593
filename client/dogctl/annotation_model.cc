#include "client/dogctl/annotation_model.h"

#include <cmath>
#include <cstdio>
#include <numbers>

namespace dog::dogctl {

std::string FrameImageName(uint64_t frame_index) {
  char name[40];
  std::snprintf(name, sizeof(name), "frame_%06llu.png",
                static_cast<unsigned long long>(frame_index));
  return name;
}

std::optional<uint64_t> FrameIndexFromName(const std::string& name) {
  const std::size_t at = name.rfind("frame_");
  if (at == std::string::npos) return std::nullopt;
  std::size_t i = at + 6;
  uint64_t value = 0;
  int digits = 0;
  while (i < name.size() && name[i] >= '0' && name[i] <= '9' && digits < 18) {
    value = value * 10 + static_cast<uint64_t>(name[i] - '0');
    ++i;
    ++digits;
  }
  if (digits == 0) return std::nullopt;
  return value;
}

int HeadingDegrees(double radians) {
  double deg = std::remainder(radians * 180.0 / std::numbers::pi, 360.0);  // [-180, 180]
  int whole = static_cast<int>(std::lround(deg));
  if (whole <= -180) whole += 360;
  return whole;
}

}  // namespace dog::dogctl
