#include "wire/params_codec.h"

#include <cmath>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace dog::wire {

absl::StatusOr<BaselineParams> BaselineParamsFromProto(const v1::BaselineParams& msg,
                                                       const BaselineParams& defaults) {
  BaselineParams params = defaults;
  if (msg.has_occupancy_threshold()) {
    const float v = msg.occupancy_threshold();
    if (!std::isfinite(v) || v < 0.0f || v > 1.0f) {
      return absl::InvalidArgumentError(
          absl::StrCat("baseline.occupancy_threshold: expected a finite value in [0, 1], got ", v));
    }
    params.occupancy_threshold = v;
  }
  if (msg.has_mahalanobis_threshold()) {
    const float v = msg.mahalanobis_threshold();
    if (!std::isfinite(v) || v < 0.0f) {
      return absl::InvalidArgumentError(
          absl::StrCat("baseline.mahalanobis_threshold: expected a finite value >= 0, got ", v));
    }
    params.mahalanobis_threshold = v;
  }
  return params;
}

absl::StatusOr<ClusterParams> ClusterParamsFromProto(const v1::ClusterParams& msg,
                                                     const ClusterParams& defaults) {
  ClusterParams params = defaults;
  if (msg.has_eps_cells()) {
    const float v = msg.eps_cells();
    if (!std::isfinite(v) || v <= 0.0f || v > kMaxEpsCells) {
      return absl::InvalidArgumentError(absl::StrCat(
          "clustering.eps_cells: expected a finite value in (0, ", kMaxEpsCells, "], got ", v));
    }
    params.eps_cells = v;
  }
  if (msg.has_min_pts()) {
    const uint32_t v = msg.min_pts();
    if (v < 1 || v > kMaxMinPts) {
      return absl::InvalidArgumentError(
          absl::StrCat("clustering.min_pts: expected 1..", kMaxMinPts, ", got ", v));
    }
    params.min_pts = static_cast<int>(v);
  }
  return params;
}

}  // namespace dog::wire
