#include "sim/common/rng.h"

#include <cmath>
#include <numbers>

namespace dog::sim {

int64_t Rng::UniformInt(int64_t lo, int64_t hi) {
  const uint64_t span = static_cast<uint64_t>(hi - lo) + 1;
  if (span == 0) return static_cast<int64_t>(NextBits());  // full 64-bit range
  return lo + static_cast<int64_t>(NextBits() % span);
}

double Rng::Normal() {
  // Box-Muller; u1 in (0, 1] so log is finite.
  const double u1 = 1.0 - Uniform();
  const double u2 = Uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

double Rng::Exponential(double rate) { return -std::log(1.0 - Uniform()) / rate; }

}  // namespace dog::sim
