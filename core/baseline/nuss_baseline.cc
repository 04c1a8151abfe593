#include "core/baseline/nuss_baseline.h"

#include <cmath>
#include <cstddef>
#include <vector>

#include "absl/strings/str_format.h"
#include "core/grid/derived.h"

namespace dog {

absl::Status CheckBaselineParams(const BaselineParams& params) {
  if (!std::isfinite(params.occupancy_threshold) || params.occupancy_threshold < 0.0f ||
      params.occupancy_threshold > 1.0f) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "occupancy_threshold is %g, expected a value in [0, 1]", params.occupancy_threshold));
  }
  if (!std::isfinite(params.mahalanobis_threshold) || params.mahalanobis_threshold < 0.0f) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "mahalanobis_threshold is %g, expected a finite value >= 0", params.mahalanobis_threshold));
  }
  return absl::OkStatus();
}

absl::Status ClassifyBaseline(const Grid& grid, const BaselineParams& params,
                              std::span<uint8_t> labels, std::span<float> distance) {
  if (absl::Status status = CheckBaselineParams(params); !status.ok()) return status;
  const std::size_t n = grid.cell_count();
  if (labels.size() != n) {
    return absl::InvalidArgumentError(
        absl::StrFormat("labels has %d elements, expected %d (grid cells)", labels.size(), n));
  }
  if (!distance.empty() && distance.size() != n) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "distance has %d elements, expected 0 or %d (grid cells)", distance.size(), n));
  }

  // The distance m per cell (derived.h: singular/indefinite covariance -> 0). Into the caller's
  // buffer when given, else into scratch.
  std::vector<float> scratch;
  if (distance.empty()) {
    scratch.resize(n);
    distance = scratch;
  }
  ComputeMahalanobisDistance(grid, distance);

  // Branch-free per-cell decision; compiles to packed compares and blends.
  const float* const occ = grid.plane(Channel::kOccMass).data();
  const float* const free_mass = grid.plane(Channel::kFreeMass).data();
  const float* const m = distance.data();
  uint8_t* const out = labels.data();
  const float occ_threshold = params.occupancy_threshold;
  const float m_threshold = params.mahalanobis_threshold;
  constexpr auto kStatic = static_cast<uint8_t>(CellLabel::kStatic);
  constexpr auto kDynamic = static_cast<uint8_t>(CellLabel::kDynamic);
  static_assert(static_cast<uint8_t>(CellLabel::kFreeOrUnknown) == 0 && kStatic == 1 &&
                kDynamic == 2);
  for (std::size_t i = 0; i < n; ++i) {
    const uint8_t occupied = PignisticOccupancy(occ[i], free_mass[i]) >= occ_threshold;
    const uint8_t moving = m[i] >= m_threshold;
    out[i] = static_cast<uint8_t>(occupied + (occupied & moving));  // 0 free, 1 static, 2 dyn
  }
  return absl::OkStatus();
}

}  // namespace dog
