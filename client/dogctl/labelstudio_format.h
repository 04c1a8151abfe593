// Label Studio import/export: tasks JSON with pre-annotations ("predictions"), the labelling
// config that matches them, and the reader of Label Studio's JSON export.
//
// Task: {"id", "data": {"image": <image_root + file name>, "frame_index", "recording"},
//        "predictions": [{"model_version", "score" (mean region score), "result": [...]}]}.
// Per region two results share one "id": a "polygonlabels" result (from_name "label", to_name
// "image", value.points in percent of original_width/original_height, value.polygonlabels
// ["dynamic"], per-region "score") and a per-region "number" result (from_name "heading",
// value.number = heading in integer degrees, value.points repeated as Label Studio does).
// The schema is schemas/labelstudio_tasks.schema.json.
#ifndef DOG_CLIENT_DOGCTL_LABELSTUDIO_FORMAT_H_
#define DOG_CLIENT_DOGCTL_LABELSTUDIO_FORMAT_H_

#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "client/dogctl/annotation_model.h"

namespace dog::dogctl {

// `image_root` is prepended to each image file name in data.image (e.g. "/data/local-files/?d=
// labels/images/" for local storage, or a URL prefix).
std::string ToLabelStudioTasks(const AnnotationSet& set, const std::string& image_root);

// <View> with Image "image", PolygonLabels "label" (Label "dynamic") and a per-region Number
// "heading" (-180..180).
std::string LabelStudioConfigXml();

enum class LabelStudioSource {
  kAnnotations,               // only human annotations
  kAnnotationsOrPredictions,  // a task without a usable annotation falls back to its predictions
};

// Reads a Label Studio JSON export (a list of tasks). Per task the last annotation that was not
// cancelled is used; tasks without one are left out (or use their last prediction, see
// `source`). The frame comes from data.frame_index, else from the image name ("frame_<N>").
// INVALID_ARGUMENT naming the field for malformed input (points that are not [x%, y%] pairs of
// finite numbers, fewer than 3 points, missing original_width/original_height, ...).
absl::StatusOr<AnnotationSet> ParseLabelStudioExport(std::string_view text,
                                                     LabelStudioSource source);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_LABELSTUDIO_FORMAT_H_
