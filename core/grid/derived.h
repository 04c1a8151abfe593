// Per-cell quantities derived from the DOG channels (DESIGN §4, thesis §3.1.1).
#ifndef DOG_CORE_GRID_DERIVED_H_
#define DOG_CORE_GRID_DERIVED_H_

#include <span>

#include "core/grid/grid.h"

namespace dog {

// Pignistic occupancy BetP(O) = m(O) + (1 - m(O) - m(F)) / 2, in [0, 1] for valid masses.
inline float PignisticOccupancy(float occ_mass, float free_mass) {
  return occ_mass + 0.5f * (1.0f - occ_mass - free_mass);
}

// Squared Mahalanobis distance m^2 = v^T Sigma^-1 v of the mean velocity v = (vx, vy) from 0
// with Sigma = [[var_vx, cov], [cov, var_vy]]. Defined behaviour: when Sigma is singular or not
// positive definite (det <= kSingularDeterminant * max(var_vx*var_vy, tiny), or a non-positive
// variance) the distance is 0 — no evidence of motion can be claimed from a degenerate spread.
// Evaluated in double (det = var_vx*var_vy - cov^2 with one rounding; tiny = DBL_MIN); the result
// saturates at FLT_MAX, and a NaN variance or covariance also gives 0. Thread-safe (pure).
float MahalanobisSquared(float vx, float vy, float var_vx, float var_vy, float cov_vxy);
inline constexpr float kSingularDeterminant = 1e-9f;

// Normalised velocity v / sqrt(var) (thesis eq. 3.2); 0 when var <= 0.
float NormalizedVelocity(float v, float var);

// Whole-plane versions; `out` must have grid.cell_count() elements (otherwise the process aborts:
// a caller bug, not an input error).
void ComputePignisticOccupancy(const Grid& grid, std::span<float> out);
void ComputeMahalanobisDistance(const Grid& grid, std::span<float> out);  // m, not m^2

}  // namespace dog

#endif  // DOG_CORE_GRID_DERIVED_H_
