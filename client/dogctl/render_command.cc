// dogctl render: one frame of a recording as a PNG in the thesis' DOG colour coding.
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/dogctl/commands.h"
#include "client/dogctl/dog_render.h"
#include "client/dogctl/flags.h"
#include "client/dogctl/frame_source.h"
#include "wire/grid_codec.h"

namespace dog::dogctl {
namespace {

int Fail(const absl::Status& status) {
  std::fprintf(stderr, "dogctl render: %s\n", status.ToString().c_str());
  return 1;
}

// Overlay from the frame's ground truth: dynamic cells and object footprints.
absl::StatusOr<render::RenderOverlay> TruthOverlay(const ParsedFrame& frame) {
  if (!frame.truth.has_value()) {
    return absl::NotFoundError(
        absl::StrCat("--labels truth: frame ", frame.frame_index, " has no ground-truth record"));
  }
  const v1::GroundTruth& truth = *frame.truth;
  render::RenderOverlay overlay;
  if (!truth.cell_class().empty()) {
    overlay.dynamic_cells.assign(truth.cell_class().begin(), truth.cell_class().end());
  }
  for (const v1::GroundTruthObject& object : truth.objects()) {
    if (!object.moving()) continue;
    auto& polygon = overlay.polygons.emplace_back();
    for (const v1::Point2D& p : object.footprint()) polygon.push_back({p.x_m(), p.y_m()});
  }
  return overlay;
}

// Overlay from the frame's result record: labelled dynamic cells and object hulls.
absl::StatusOr<render::RenderOverlay> ResultOverlay(const ParsedFrame& frame) {
  if (!frame.result.has_value()) {
    return absl::NotFoundError(absl::StrCat("--labels result: frame ", frame.frame_index,
                                            " has no result record (make one with dogctl "
                                            "replay --out)"));
  }
  const v1::InferenceResponse& result = *frame.result;
  render::RenderOverlay overlay;
  overlay.dynamic_cells.assign(result.labels().begin(), result.labels().end());
  for (const v1::DynamicObject& object : result.objects()) {
    auto& polygon = overlay.polygons.emplace_back();
    for (const v1::Point2D& p : object.hull()) polygon.push_back({p.x_m(), p.y_m()});
  }
  return overlay;
}

}  // namespace

int RunRenderCommand(std::span<const std::string> args) {
  std::string input, out, labels = "none";
  int64_t frame_index = 0, scale = 2;
  double occupancy = kDefaultOccupancyThreshold, min_speed = 0.5, full_speed = 10.0;
  bool no_legend = false;
  FlagParser parser("dogctl render",
                    "Renders one frame as a PNG in the DOG colour coding of Piewak (2016), "
                    "Figure 2.5: grey level = occupancy (free light, unknown mid grey, occupied "
                    "dark); occupied moving cells coloured by direction of motion (hue, see the "
                    "colour wheel), saturation and brightness by speed.");
  parser.AddPositional("FILE.dogrec", "Recording to read", &input);
  parser.AddInt("frame", "N", "Frame index (from 0)", &frame_index, 0, INT64_MAX);
  parser.AddString("out", "FILE.png", "PNG file to write", &out);
  parser.Require("out");
  parser.AddChoice("labels", {"none", "truth", "result"},
                   "Overlay the frame's ground truth or result: dynamic cells outlined in "
                   "magenta, objects in red",
                   &labels);
  parser.AddInt("scale", "K", "Pixels per cell", &scale, 1, 32);
  parser.AddDouble("occupancy-threshold", "P", "BetP(O) from which a cell may be coloured",
                   &occupancy, 0.0, 1.0);
  parser.AddDouble("min-speed", "MPS", "Slower occupied cells stay grey", &min_speed, 0.0, 1e3);
  parser.AddDouble("full-speed", "MPS", "Speed of full saturation", &full_speed, 1e-3, 1e3);
  parser.AddBool("no-legend", "Leave out the colour wheel", &no_legend);
  if (absl::Status s = parser.Parse(args); !s.ok()) return ReportUsageError(parser, s);
  if (parser.help_requested()) {
    std::fputs(parser.Usage().c_str(), stdout);
    return 0;
  }
  if (full_speed <= min_speed) {
    return ReportUsageError(
        parser, absl::InvalidArgumentError(absl::StrCat("--full-speed: must be above --min-speed (",
                                                        min_speed, "), got ", full_speed)));
  }

  auto frame = ReadFrame(input, static_cast<uint64_t>(frame_index));
  if (!frame.ok()) return Fail(frame.status());
  auto grid = wire::GridFromProto(frame->grid);
  if (!grid.ok()) return Fail(grid.status());

  render::RenderOverlay overlay;
  if (labels != "none") {
    auto made = labels == "truth" ? TruthOverlay(*frame) : ResultOverlay(*frame);
    if (!made.ok()) return Fail(made.status());
    overlay = *std::move(made);
  }
  render::RenderOptions options;
  options.scale = static_cast<int>(scale);
  options.occupancy_threshold = static_cast<float>(occupancy);
  options.min_speed_mps = static_cast<float>(min_speed);
  options.full_speed_mps = static_cast<float>(full_speed);
  options.legend = !no_legend;
  auto image = render::RenderDog(*grid, options, overlay);
  if (!image.ok()) return Fail(image.status());
  if (absl::Status s = render::WritePng(*image, out); !s.ok()) return Fail(s);
  std::printf("wrote %s (%dx%d px, frame %lld)\n", out.c_str(), image->cols, image->rows,
              static_cast<long long>(frame_index));
  return 0;
}

}  // namespace dog::dogctl
