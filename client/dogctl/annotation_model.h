// The tool-independent form of pre-labels and corrected labels that dogctl label exports to and
// imports from COCO, CVAT and Label Studio. Coordinates are image pixels of the frame rendered one
// cell per pixel: x grows with the column, y with the row, (0, 0) is the outer top-left corner of
// cell (0, 0), so the centre of cell (r, c) is (c + 0.5, r + 0.5).
#ifndef DOG_CLIENT_DOGCTL_ANNOTATION_MODEL_H_
#define DOG_CLIENT_DOGCTL_ANNOTATION_MODEL_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace dog::dogctl {

// The one label class of the exports (category id 1 in COCO).
inline constexpr char kDynamicLabel[] = "dynamic";

struct PixelPoint {
  double x = 0.0;
  double y = 0.0;
  bool operator==(const PixelPoint&) const = default;
};

struct Region {
  std::string label = kDynamicLabel;
  std::vector<PixelPoint> polygon;  // at least 3 points
  // Direction of motion in whole degrees, counter-clockwise from world +x (image right), in
  // (-180, 180]; nullopt when the annotation has none.
  std::optional<int> heading_deg;
  std::optional<double> score;  // pre-label confidence in [0, 1]
};

struct FrameAnnotation {
  uint64_t frame_index = 0;
  std::string image_name;  // "frame_000042.png"
  int width = 0;           // cols
  int height = 0;          // rows
  std::vector<Region> regions;
};

struct AnnotationSet {
  std::string recording;      // source recording (informational)
  std::string model_version;  // "<model>:<version>" of the pre-labels
  std::vector<FrameAnnotation> frames;
};

// "frame_000042.png".
std::string FrameImageName(uint64_t frame_index);

// The frame index encoded in an image name or path: the digits after the last "frame_" (tools
// add prefixes such as "/data/upload/3/8f2a1c-frame_000042.png"); nullopt when there are none.
std::optional<uint64_t> FrameIndexFromName(const std::string& name);

// Integer degrees in (-180, 180] of an angle in radians.
int HeadingDegrees(double radians);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_ANNOTATION_MODEL_H_
