// Inline bodies of the per-cell formulas of derived.h, shared by derived.cc and encoding.cc so
// that plane loops can inline (and vectorise) them. Internal to core/grid: include derived.h
// instead; the contracts are documented there.
#ifndef DOG_CORE_GRID_INTERNAL_CELL_MATH_H_
#define DOG_CORE_GRID_INTERNAL_CELL_MATH_H_

#include <algorithm>
#include <cfloat>
#include <cmath>

namespace dog::internal {

// See dog::MahalanobisSquared. Evaluated in double: the products of two floats
// (var_vx * var_vy, cov^2, v^2 ...) are exact in double, so the determinant carries a single
// rounding and cannot underflow or overflow for finite float inputs. Conditions are written so
// that NaN inputs fall on the "0" side.
inline float MahalanobisSquared(float vx, float vy, float var_vx, float var_vy, float cov_vxy,
                                float singular_determinant) {
  if (!(var_vx > 0.0f) || !(var_vy > 0.0f)) return 0.0f;
  const double a = var_vx;
  const double b = var_vy;
  const double c = cov_vxy;
  const double ab = a * b;
  const double det = ab - c * c;
  if (!(det > static_cast<double>(singular_determinant) * std::max(ab, DBL_MIN))) return 0.0f;
  const double x = vx;
  const double y = vy;
  // v^T adj(Sigma) v; >= 0 in exact arithmetic for positive definite Sigma.
  const double q = b * x * x - 2.0 * c * x * y + a * y * y;
  if (!(q > 0.0)) return 0.0f;
  return static_cast<float>(std::min(q / det, static_cast<double>(FLT_MAX)));
}

// See dog::NormalizedVelocity.
inline float NormalizedVelocity(float v, float var) {
  return var > 0.0f ? v / std::sqrt(var) : 0.0f;
}

}  // namespace dog::internal

#endif  // DOG_CORE_GRID_INTERNAL_CELL_MATH_H_
