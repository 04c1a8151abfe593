// Request parameters on the wire (dog.v1.BaselineParams, dog.v1.ClusterParams) -> core
// parameters. Unset fields take the given defaults; set fields are range-checked here so errors
// name the wire field ("baseline.occupancy_threshold", "clustering.eps_cells", ...).
#ifndef DOG_WIRE_PARAMS_CODEC_H_
#define DOG_WIRE_PARAMS_CODEC_H_

#include "absl/status/statusor.h"
#include "core/baseline/nuss_baseline.h"
#include "core/objects/objects.h"
#include "dog/v1/inference.pb.h"

namespace dog::wire {

// INVALID_ARGUMENT naming the field: occupancy_threshold must be finite in [0, 1],
// mahalanobis_threshold finite and >= 0.
absl::StatusOr<BaselineParams> BaselineParamsFromProto(const v1::BaselineParams& msg,
                                                       const BaselineParams& defaults);

// INVALID_ARGUMENT naming the field: eps_cells finite and > 0 (at most 16 cells, which bounds the
// neighbourhood search), min_pts in 1..10000.
absl::StatusOr<ClusterParams> ClusterParamsFromProto(const v1::ClusterParams& msg,
                                                     const ClusterParams& defaults);

inline constexpr float kMaxEpsCells = 16.0f;
inline constexpr uint32_t kMaxMinPts = 10000;

}  // namespace dog::wire

#endif  // DOG_WIRE_PARAMS_CODEC_H_
