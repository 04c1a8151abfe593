// dogctl label: pre-labels a recording for CVAT and Label Studio (and `dogctl label import`
// reads the corrected annotations back; see label_import_command.cc).
#include <cstdio>
#include <set>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "client/dog_client.h"
#include "client/dogctl/client_flags.h"
#include "client/dogctl/coco_format.h"
#include "client/dogctl/commands.h"
#include "client/dogctl/cvat_format.h"
#include "client/dogctl/flags.h"
#include "client/dogctl/frame_source.h"
#include "client/dogctl/label_runner.h"
#include "client/dogctl/labelstudio_format.h"
#include "client/dogctl/output_files.h"
#include "client/dogctl/progress.h"

namespace dog::dogctl {
namespace {

int Fail(const absl::Status& status) {
  std::fprintf(stderr, "dogctl label: %s\n", status.ToString().c_str());
  return 1;
}

absl::StatusOr<std::set<std::string>> ParseFormats(const std::string& text) {
  std::set<std::string> formats;
  for (absl::string_view f : absl::StrSplit(text, ',', absl::SkipEmpty())) {
    if (f != "coco" && f != "cvat" && f != "labelstudio") {
      return absl::InvalidArgumentError(absl::StrCat(
          "--formats: expected a comma-separated list of coco, cvat, labelstudio; got '",
          std::string(f), "'"));
    }
    formats.insert(std::string(f));
  }
  return formats;
}

absl::Status WriteOutputs(const AnnotationSet& set, const std::set<std::string>& formats,
                          const std::string& out, const std::string& image_root) {
  if (formats.contains("coco")) {
    const std::string dir = JoinPath(out, "annotations");
    if (absl::Status s = EnsureDirectory(dir); !s.ok()) return s;
    if (absl::Status s =
            io::WriteFileAtomic(JoinPath(dir, "instances_default.json"), ToCocoJson(set));
        !s.ok()) {
      return s;
    }
  }
  if (formats.contains("cvat")) {
    const std::string dir = JoinPath(out, "cvat");
    if (absl::Status s = EnsureDirectory(dir); !s.ok()) return s;
    if (absl::Status s = io::WriteFileAtomic(JoinPath(dir, "annotations.xml"), ToCvatXml(set));
        !s.ok()) {
      return s;
    }
  }
  if (formats.contains("labelstudio")) {
    const std::string dir = JoinPath(out, "labelstudio");
    if (absl::Status s = EnsureDirectory(dir); !s.ok()) return s;
    if (absl::Status s =
            io::WriteFileAtomic(JoinPath(dir, "tasks.json"), ToLabelStudioTasks(set, image_root));
        !s.ok()) {
      return s;
    }
    if (absl::Status s = io::WriteFileAtomic(JoinPath(dir, "config.xml"), LabelStudioConfigXml());
        !s.ok()) {
      return s;
    }
  }
  return absl::OkStatus();
}

}  // namespace

int RunLabelCommand(std::span<const std::string> args) {
  if (!args.empty() && args[0] == "import") return RunLabelImportCommand(args.subspan(1));
  std::string input, out, task = "orient", model, heading = "auto",
                          formats_text = "coco,cvat,labelstudio",
                          image_root = "/data/local-files/?d=images/", auto_out;
  int64_t every = 1, min_pts = 3, min_cluster_cells = 0;
  double eps = 2.0, occupancy = -1, mahalanobis = -1, decision = -1, min_norm_velocity = 0,
         min_p = 0;
  bool auto_mode = false;
  ClientFlags client_flags;
  FlagParser parser(
      "dogctl label",
      "Pre-labels a recording (thesis §4.1.2): per frame the server's dynamic objects (Orient, "
      "Segment, or Baseline for the thesis' original toolchain) become polygons with a heading "
      "and a score, written as COCO instances JSON (DIR/annotations/instances_default.json) and "
      "CVAT for images 1.1 XML (DIR/cvat/annotations.xml) for CVAT, Label Studio tasks with "
      "predictions and the labelling config (DIR/labelstudio/), and one PNG per frame "
      "(DIR/images/, one cell per pixel, thesis colour coding). 'dogctl label import' reads "
      "corrected annotations back. --auto labels for semi-supervised training (thesis §3.3) "
      "with false-positive suppression.");
  parser.AddPositional("FILE.dogrec", "Recording to label", &input);
  parser.AddString("out", "DIR", "Output directory", &out);
  parser.Require("out");
  parser.AddChoice("task", {"orient", "segment", "baseline"}, "What the server computes", &task);
  parser.AddString("model", "NAME", "Model (default: the server's default for the task)", &model);
  parser.AddChoice("heading", {"auto", "cnn", "velocity"},
                   "Heading of a region: CNN heads, mean velocity, or CNN when present", &heading);
  parser.AddString("formats", "LIST", "Annotation formats: coco, cvat, labelstudio", &formats_text);
  parser.AddString("image-root", "PREFIX",
                   "Label Studio: prefix of data.image before the PNG file name", &image_root);
  parser.AddInt("every", "N", "Label every N-th frame", &every, 1, 1 << 30);
  parser.AddDouble("eps-cells", "E", "DBSCAN radius in cells", &eps, 1e-3, 16.0);
  parser.AddInt("min-pts", "N", "DBSCAN minimum points", &min_pts, 1, 10000);
  parser.AddDouble("occupancy-threshold", "P", "BetP(O) for occupied (default: server's)",
                   &occupancy, 0.0, 1.0);
  parser.AddDouble("mahalanobis-threshold", "M", "Baseline distance threshold (default: server's)",
                   &mahalanobis, 0.0, 1e6);
  parser.AddDouble("decision-threshold", "P", "CNN probability threshold (default: the model's)",
                   &decision, 0.0, 1.0);
  parser.AddBool("auto", "Automatic labels with false-positive suppression (thesis §3.3)",
                 &auto_mode);
  parser.AddString("auto-out", "FILE.dogrec",
                   "--auto: recording with the automatic labels as kGroundTruth records "
                   "(default DIR/auto_labels.dogrec)",
                   &auto_out);
  parser.AddDouble("min-normalized-velocity", "V",
                   "--auto: drop clusters whose mean normalised velocity is below V",
                   &min_norm_velocity, 0.0, 1e6);
  parser.AddDouble("min-p", "P", "--auto: drop clusters with p = m * v below P (thesis eq. 3.10)",
                   &min_p, 0.0, 1e9);
  parser.AddInt("min-cluster-cells", "N", "--auto: drop clusters with fewer cells",
                &min_cluster_cells, 0, 1 << 24);
  AddClientFlags(parser, &client_flags);
  if (absl::Status s = parser.Parse(args); !s.ok()) return ReportUsageError(parser, s);
  if (parser.help_requested()) {
    std::fputs(parser.Usage().c_str(), stdout);
    std::fputs("\nSee also: dogctl label import --help\n", stdout);
    return 0;
  }
  auto formats = ParseFormats(formats_text);
  if (!formats.ok()) return ReportUsageError(parser, formats.status());
  for (const char* flag : {"auto-out", "min-normalized-velocity", "min-p", "min-cluster-cells"}) {
    if (!auto_mode && parser.IsSet(flag)) {
      return ReportUsageError(
          parser, absl::InvalidArgumentError(absl::StrCat("--", flag, ": only with --auto")));
    }
  }

  LabelSettings settings;
  settings.task = task == "orient"    ? v1::TASK_ORIENT
                  : task == "segment" ? v1::TASK_SEGMENT
                                      : v1::TASK_BASELINE;
  settings.model_name = model;
  settings.heading = heading == "cnn"        ? HeadingSource::kCnn
                     : heading == "velocity" ? HeadingSource::kVelocity
                                             : HeadingSource::kAuto;
  settings.clustering = ClusterParams{static_cast<float>(eps), static_cast<int>(min_pts)};
  if (parser.IsSet("occupancy-threshold")) settings.occupancy_threshold = occupancy;
  if (parser.IsSet("mahalanobis-threshold")) settings.mahalanobis_threshold = mahalanobis;
  if (parser.IsSet("decision-threshold")) settings.decision_threshold = decision;
  settings.every = static_cast<uint64_t>(every);
  settings.images_dir = JoinPath(out, "images");
  if (auto_mode) {
    settings.auto_filter =
        AutoFilter{min_norm_velocity, min_p, static_cast<int>(min_cluster_cells)};
    settings.auto_out = auto_out.empty() ? JoinPath(out, "auto_labels.dogrec") : auto_out;
  }

  auto frames = CountFrames(input);
  if (!frames.ok()) return Fail(frames.status());
  auto source = FrameSource::Open(input);
  if (!source.ok()) return Fail(source.status());
  auto client = client::DogClient::Connect(client_flags.server, ToClientOptions(client_flags));
  if (!client.ok()) return Fail(client.status());
  if (absl::Status s = EnsureDirectory(out); !s.ok()) return Fail(s);

  AnnotationSet set;
  set.recording = input;
  LabelReport report;
  ProgressReporter progress(stderr, IsTerminal(stderr), "label", *frames);
  absl::Status status = RunLabelling(*client, *source, settings, set, report, progress);
  progress.Finish(*frames);
  if (status.ok()) status = WriteOutputs(set, *formats, out, image_root);
  if (!status.ok()) return Fail(status);
  std::printf("labelled %llu frames, %llu objects (model %s)",
              static_cast<unsigned long long>(report.frames),
              static_cast<unsigned long long>(report.objects), report.model_version.c_str());
  if (auto_mode) {
    std::printf(", %llu clusters suppressed; labels: %s",
                static_cast<unsigned long long>(report.suppressed), settings.auto_out.c_str());
  }
  std::printf("\nwrote %s (images/, %s)\n", out.c_str(), absl::StrJoin(*formats, ", ").c_str());
  return 0;
}

}  // namespace dog::dogctl
