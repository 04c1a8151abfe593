// dogctl label import: corrected annotations -> ground-truth label planes (label_import.h).
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "absl/strings/str_cat.h"
#include "client/dogctl/commands.h"
#include "client/dogctl/flags.h"
#include "client/dogctl/label_import.h"

namespace dog::dogctl {

int RunLabelImportCommand(std::span<const std::string> args) {
  std::string annotations, recording, out, npy, format = "auto";
  bool use_predictions = false, all_cells = false;
  double occupancy = kDefaultOccupancyThreshold;
  FlagParser parser(
      "dogctl label import",
      "Reads corrected annotations (COCO JSON or CVAT for images 1.1 XML exported from CVAT, or "
      "a Label Studio JSON export) and writes ground-truth label planes for training: a cell is "
      "dynamic when its centre lies inside a 'dynamic' polygon and the DOG marks it occupied; "
      "other occupied cells are static. Writes a recording with the frames and kGroundTruth "
      "records (--out) and/or labels.npy, heading.npy and frame_index.npy (--npy). Frames "
      "without an annotation are left out.");
  parser.AddPositional("ANNOTATIONS", "COCO .json, CVAT .xml or Label Studio export .json",
                       &annotations);
  parser.AddString("recording", "FILE.dogrec", "The recording the annotations were made from",
                   &recording);
  parser.Require("recording");
  parser.AddString("out", "FILE.dogrec", "Recording to write (grids + ground truth)", &out);
  parser.AddString("npy", "DIR", "Write labels.npy, heading.npy, frame_index.npy here", &npy);
  parser.AddChoice("format", {"auto", "coco", "cvat", "labelstudio"},
                   "Annotation format (auto: from the content)", &format);
  parser.AddBool("use-predictions",
                 "Label Studio: tasks without an annotation use their predictions",
                 &use_predictions);
  parser.AddBool("all-cells-in-polygon", "Every cell inside a polygon is dynamic, occupied or not",
                 &all_cells);
  parser.AddDouble("occupancy-threshold", "P", "BetP(O) for occupied cells", &occupancy, 0.0, 1.0);
  if (absl::Status s = parser.Parse(args); !s.ok()) return ReportUsageError(parser, s);
  if (parser.help_requested()) {
    std::fputs(parser.Usage().c_str(), stdout);
    return 0;
  }
  if (out.empty() && npy.empty()) {
    return ReportUsageError(
        parser, absl::InvalidArgumentError("expected --out FILE.dogrec and/or --npy DIR"));
  }
  std::ifstream in(annotations, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "dogctl label import: cannot open '%s'\n", annotations.c_str());
    return 1;
  }
  std::ostringstream text;
  text << in.rdbuf();
  const AnnotationFormat f = format == "coco"          ? AnnotationFormat::kCoco
                             : format == "cvat"        ? AnnotationFormat::kCvat
                             : format == "labelstudio" ? AnnotationFormat::kLabelStudio
                                                       : AnnotationFormat::kAuto;
  auto set = ParseAnnotations(text.str(), f,
                              use_predictions ? LabelStudioSource::kAnnotationsOrPredictions
                                              : LabelStudioSource::kAnnotations);
  if (!set.ok()) {
    std::fprintf(stderr, "dogctl label import: %s: %s\n", annotations.c_str(),
                 std::string(set.status().message()).c_str());
    return 1;
  }
  ImportSettings settings;
  settings.recording = recording;
  settings.out = out;
  settings.npy_dir = npy;
  settings.truth.occupancy_threshold = static_cast<float>(occupancy);
  settings.truth.all_cells_in_polygon = all_cells;
  auto report = ImportAnnotations(*set, settings);
  if (!report.ok()) {
    std::fprintf(stderr, "dogctl label import: %s\n", report.status().ToString().c_str());
    return 1;
  }
  std::printf("imported %llu frames, %llu dynamic regions (%llu recording frames unannotated)\n",
              static_cast<unsigned long long>(report->frames),
              static_cast<unsigned long long>(report->regions),
              static_cast<unsigned long long>(report->skipped));
  return 0;
}

}  // namespace dog::dogctl
