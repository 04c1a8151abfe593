// The pre-labelling loop of dogctl label (thesis §4.1.2, Figure 4.2): per frame one call to the
// server (Orient, Segment or Baseline), the response's objects (clusters, convex hulls,
// headings) turned into annotation regions, the frame rendered one cell per pixel in the thesis'
// colour coding, and with `auto_filter` the semi-supervised false-positive suppression (thesis
// §3.3) with ground-truth records for training.
#ifndef DOG_CLIENT_DOGCTL_LABEL_RUNNER_H_
#define DOG_CLIENT_DOGCTL_LABEL_RUNNER_H_

#include <cstdint>
#include <optional>
#include <string>

#include "absl/status/status.h"
#include "client/dog_client.h"
#include "client/dogctl/annotation_model.h"
#include "client/dogctl/auto_filter.h"
#include "client/dogctl/frame_source.h"
#include "client/dogctl/progress.h"
#include "core/grid/grid.h"
#include "core/objects/objects.h"
#include "dog/v1/inference.pb.h"

namespace dog::dogctl {

enum class HeadingSource {
  kAuto,      // the CNN heading when the response has one, else the velocity heading
  kCnn,       // the CNN heading; objects without one are exported without a heading
  kVelocity,  // atan2 of the mean DOG velocity (thesis eq. 3.9), as the thesis' toolchain
};

struct LabelSettings {
  v1::Task task = v1::TASK_ORIENT;
  std::string model_name;
  HeadingSource heading = HeadingSource::kAuto;
  ClusterParams clustering;                  // sent explicitly, so client and server agree
  std::optional<float> occupancy_threshold;  // unset: the server's default
  std::optional<float> mahalanobis_threshold;
  std::optional<float> decision_threshold;
  uint64_t every = 1;      // label frames 0, every, 2 * every, ...
  std::string images_dir;  // PNGs go here (created)
  std::optional<AutoFilter> auto_filter;
  std::string auto_out;  // with auto_filter: recording with kGroundTruth records
};

// The annotation region of a server object: the outer-corner polygon of its hull, the heading
// by `source`, the score.
Region RegionFromObject(const GridGeometry& geometry, const v1::DynamicObject& object,
                        HeadingSource source);

struct LabelReport {
  uint64_t frames = 0;        // frames labelled
  uint64_t objects = 0;       // regions exported
  uint64_t suppressed = 0;    // clusters removed by the auto filter
  std::string model_version;  // "<model_name>:<model_version>" of the answers
};

// Runs the loop over `source`; fills `out` (one FrameAnnotation per labelled frame) and
// `report`. Any failing call or write ends the run with that error, naming the frame.
absl::Status RunLabelling(const client::DogClient& client, FrameSource& source,
                          const LabelSettings& settings, AnnotationSet& out, LabelReport& report,
                          ProgressReporter& progress);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_LABEL_RUNNER_H_
