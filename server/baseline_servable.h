// The Nuss et al. baseline (core/baseline) as a Servable: model "nuss_baseline", version "1",
// backend "native", task TASK_BASELINE. Thresholds and clustering parameters come from the
// request where set, else from the defaults given at construction (server config).
#ifndef DOG_SERVER_BASELINE_SERVABLE_H_
#define DOG_SERVER_BASELINE_SERVABLE_H_

#include <memory>
#include <span>

#include "absl/status/statusor.h"
#include "core/baseline/nuss_baseline.h"
#include "core/objects/objects.h"
#include "server/servable.h"

namespace dog::server {

inline constexpr char kBaselineModelName[] = "nuss_baseline";
inline constexpr char kBaselineModelVersion[] = "1";

class BaselineServable final : public Servable {
 public:
  // INVALID_ARGUMENT when a default is out of range.
  static absl::StatusOr<std::unique_ptr<BaselineServable>> Create(const BaselineParams& baseline,
                                                                  const ClusterParams& clustering);

  const v1::ModelInfo& info() const override { return info_; }
  absl::Status CheckRequest(v1::Task task, const v1::InferenceRequest& request) const override;
  absl::StatusOr<FrameResult> Run(v1::Task task, const v1::InferenceRequest& request,
                                  const Grid& grid, ServableTiming* timing) const override;

 private:
  BaselineServable(const BaselineParams& baseline, const ClusterParams& clustering);

  BaselineParams baseline_;
  ClusterParams clustering_;
  v1::ModelInfo info_;
};

// Object score of the baseline (inference.proto DynamicObject.score): the fraction of the
// object's cells whose Mahalanobis distance is at least 2 x mahalanobis_threshold.
float BaselineObjectScore(const DynamicObject& object, std::span<const float> distance,
                          float mahalanobis_threshold);

}  // namespace dog::server

#endif  // DOG_SERVER_BASELINE_SERVABLE_H_
