#include "core/grid/derived.h"

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>

#include "core/grid/internal/cell_math.h"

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

float MahalanobisSquared(float vx, float vy, float var_vx, float var_vy, float cov_vxy) {
  return internal::MahalanobisSquared(vx, vy, var_vx, var_vy, cov_vxy, kSingularDeterminant);
}

float NormalizedVelocity(float v, float var) { return internal::NormalizedVelocity(v, var); }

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
    out[i] = std::sqrt(internal::MahalanobisSquared(vx[i], vy[i], var_x[i], var_y[i], cov[i],
                                                    kSingularDeterminant));
  }
}

}  // namespace dog
