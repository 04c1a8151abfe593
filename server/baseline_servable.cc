#include "server/baseline_servable.h"

#include <memory>
#include <utility>
#include <vector>

#include "absl/memory/memory.h"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "server/stage_clock.h"
#include "wire/params_codec.h"

namespace dog::server {

absl::StatusOr<std::unique_ptr<BaselineServable>> BaselineServable::Create(
    const BaselineParams& baseline, const ClusterParams& clustering) {
  if (absl::Status s = CheckBaselineParams(baseline); !s.ok()) return s;
  if (absl::Status s = CheckClusterParams(clustering); !s.ok()) return s;
  return absl::WrapUnique(new BaselineServable(baseline, clustering));
}

BaselineServable::BaselineServable(const BaselineParams& baseline, const ClusterParams& clustering)
    : baseline_(baseline), clustering_(clustering) {
  info_.set_name(kBaselineModelName);
  info_.set_version(kBaselineModelVersion);
  info_.set_architecture("nuss_baseline");
  info_.add_tasks(v1::TASK_BASELINE);
  info_.set_input_encoding(0);
  info_.add_classes("free_or_unknown");
  info_.add_classes("static");
  info_.add_classes("dynamic");
  info_.set_backend("native");
  info_.set_precision("fp32");
  info_.set_ready(true);
  auto& p = *info_.mutable_parameters();
  p["occupancy_threshold"] = absl::StrCat(baseline_.occupancy_threshold);
  p["mahalanobis_threshold"] = absl::StrCat(baseline_.mahalanobis_threshold);
  p["clustering"] = "dbscan";
  p["cluster_eps_cells"] = absl::StrCat(clustering_.eps_cells);
  p["cluster_min_pts"] = absl::StrCat(clustering_.min_pts);
  p["occupancy"] = "pignistic BetP(O) = m(O) + (1 - m(O) - m(F)) / 2 >= occupancy_threshold";
  p["decision"] =
      "occupied and Mahalanobis distance of mean velocity from 0 >= "
      "mahalanobis_threshold";
}

absl::Status BaselineServable::CheckRequest(v1::Task task,
                                            const v1::InferenceRequest& request) const {
  if (task != v1::TASK_BASELINE) {
    return absl::InvalidArgumentError(
        absl::StrCat("model \"", kBaselineModelName, "\" serves only the Baseline task"));
  }
  if (absl::StatusOr<BaselineParams> p =
          wire::BaselineParamsFromProto(request.baseline(), baseline_);
      !p.ok()) {
    return p.status();
  }
  if (absl::StatusOr<ClusterParams> c =
          wire::ClusterParamsFromProto(request.clustering(), clustering_);
      !c.ok()) {
    return c.status();
  }
  return absl::OkStatus();
}

absl::StatusOr<FrameResult> BaselineServable::Run(v1::Task task,
                                                  const v1::InferenceRequest& request,
                                                  const Grid& grid, ServableTiming* timing) const {
  StageClock clock;
  if (absl::Status s = CheckRequest(task, request); !s.ok()) return s;
  // CheckRequest validated both; these cannot fail now.
  const BaselineParams params = *wire::BaselineParamsFromProto(request.baseline(), baseline_);
  const ClusterParams clustering = *wire::ClusterParamsFromProto(request.clustering(), clustering_);
  FrameResult result;
  result.labels.resize(grid.cell_count());
  std::vector<float> distance(grid.cell_count());
  result.occupancy_threshold = params.occupancy_threshold;
  result.mahalanobis_threshold = params.mahalanobis_threshold;
  timing->preprocess_us = clock.LapUs();

  const absl::Status classified =
      ClassifyBaseline(grid, params, MutableLabelBytes(result.labels), distance);
  if (!classified.ok()) return classified;
  timing->infer_us = clock.LapUs();

  absl::StatusOr<DynamicCellClusters> clusters =
      ClusterDynamicCellsSparse(grid.geometry(), LabelBytes(result.labels), clustering);
  if (!clusters.ok()) return clusters.status();
  result.objects = ExtractObjects(grid, *clusters);
  for (DynamicObject& object : result.objects) {
    object.score = BaselineObjectScore(object, distance, params.mahalanobis_threshold);
  }
  timing->postprocess_us = clock.LapUs();
  return result;
}

float BaselineObjectScore(const DynamicObject& object, std::span<const float> distance,
                          float mahalanobis_threshold) {
  if (object.cells.empty()) return 0.0f;
  const float strong = 2.0f * mahalanobis_threshold;
  std::size_t count = 0;
  for (int cell : object.cells) {
    if (cell >= 0 && static_cast<std::size_t>(cell) < distance.size() && distance[cell] >= strong) {
      ++count;
    }
  }
  return static_cast<float>(count) / static_cast<float>(object.cells.size());
}

}  // namespace dog::server
