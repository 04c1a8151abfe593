#include "core/grid/derived.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>

namespace dog {
namespace {

// A wrongly sized output span is a programming error of the caller: fail loudly.
void CheckOutputSize(std::size_t got, std::size_t cells, const char* function) {
  if (got != cells) {
    std::fprintf(stderr, "%s: output span has %zu elements, grid has %zu cells\n", function, got,
                 cells);
    std::abort();
  }
}

}  // namespace

// Evaluated in double: the products of two floats (var_vx * var_vy, cov^2, v^2 ...) are exact in
// double, so the determinant carries a single rounding and cannot underflow or overflow for
// finite float inputs. Conditions are written so that NaN inputs fall on the "0" side.
float MahalanobisSquared(float vx, float vy, float var_vx, float var_vy, float cov_vxy) {
  if (!(var_vx > 0.0f) || !(var_vy > 0.0f)) return 0.0f;
  const double a = var_vx;
  const double b = var_vy;
  const double c = cov_vxy;
  const double ab = a * b;
  const double det = ab - c * c;
  if (!(det > static_cast<double>(kSingularDeterminant) * std::max(ab, DBL_MIN))) return 0.0f;
  const double x = vx;
  const double y = vy;
  // v^T adj(Sigma) v; >= 0 in exact arithmetic for positive definite Sigma.
  const double q = b * x * x - 2.0 * c * x * y + a * y * y;
  if (!(q > 0.0)) return 0.0f;
  return static_cast<float>(std::min(q / det, static_cast<double>(FLT_MAX)));
}

float NormalizedVelocity(float v, float var) {
  if (!(var > 0.0f)) return 0.0f;
  return v / std::sqrt(var);
}

void ComputePignisticOccupancy(const Grid& grid, std::span<float> out) {
  const auto occ = grid.plane(Channel::kOccMass);
  const auto free_mass = grid.plane(Channel::kFreeMass);
  CheckOutputSize(out.size(), grid.cell_count(), "ComputePignisticOccupancy");
  const std::size_t n = out.size();
  for (std::size_t i = 0; i < n; ++i) out[i] = PignisticOccupancy(occ[i], free_mass[i]);
}

void ComputeMahalanobisDistance(const Grid& grid, std::span<float> out) {
  const auto vx = grid.plane(Channel::kVelX);
  const auto vy = grid.plane(Channel::kVelY);
  const auto var_x = grid.plane(Channel::kVarVx);
  const auto var_y = grid.plane(Channel::kVarVy);
  const auto cov = grid.plane(Channel::kCovVxy);
  CheckOutputSize(out.size(), grid.cell_count(), "ComputeMahalanobisDistance");
  const std::size_t n = out.size();
  for (std::size_t i = 0; i < n; ++i) {
    out[i] = std::sqrt(MahalanobisSquared(vx[i], vy[i], var_x[i], var_y[i], cov[i]));
  }
}

}  // namespace dog
