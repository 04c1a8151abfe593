// dogctl label import: corrected annotations (COCO JSON, CVAT for images 1.1 XML, Label Studio
// JSON export) back into ground-truth label planes of their recording (label_truth.h), written as
// a recording with kGroundTruth records and/or NPY arrays. Only annotated frames are written
// (frames the annotators skipped are left out, as in the thesis' toolchain, §4.1.2).
#ifndef DOG_CLIENT_DOGCTL_LABEL_IMPORT_H_
#define DOG_CLIENT_DOGCTL_LABEL_IMPORT_H_

#include <cstdint>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "client/dogctl/annotation_model.h"
#include "client/dogctl/label_truth.h"
#include "client/dogctl/labelstudio_format.h"

namespace dog::dogctl {

enum class AnnotationFormat { kAuto, kCoco, kCvat, kLabelStudio };

// kAuto: XML (first non-blank character '<') is CVAT, a JSON list is Label Studio, a JSON object
// COCO. INVALID_ARGUMENT from the parser, naming the field.
absl::StatusOr<AnnotationSet> ParseAnnotations(std::string_view text, AnnotationFormat format,
                                               LabelStudioSource label_studio_source);

struct ImportSettings {
  std::string recording;  // the recording the annotations were made from
  std::string out;        // .dogrec to write (empty: none)
  std::string npy_dir;    // labels.npy, heading.npy, frame_index.npy (empty: none)
  TruthOptions truth;
};

struct ImportReport {
  uint64_t frames = 0;   // annotated frames written
  uint64_t regions = 0;  // dynamic regions applied
  uint64_t skipped = 0;  // recording frames without an annotation
};

// FAILED_PRECONDITION when an annotation names a frame the recording does not have, two
// annotations name one frame, or an image size differs from its grid (naming the frame).
absl::StatusOr<ImportReport> ImportAnnotations(const AnnotationSet& set,
                                               const ImportSettings& settings);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_LABEL_IMPORT_H_
