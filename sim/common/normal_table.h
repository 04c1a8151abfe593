// Standard normal samples from 16 random bits through a piecewise-linear inverse CDF: 4097
// knots k_i = Phi^-1((i + 0.5) / 4097), linearly interpolated. The
// table is 16 KiB, so it stays in L1 cache (a 65536-entry table thrashed L2 on the particle
// filter's 2e6 draws per frame). Used for the particle filter's process noise and birth
// velocities, where Box-Muller per particle would dominate the frame time. Tails are truncated
// at |x| <= 3.7; mean 0 (symmetric) and variance 1 within 4e-3. Immutable after construction;
// thread-safe.
#ifndef DOG_SIM_COMMON_NORMAL_TABLE_H_
#define DOG_SIM_COMMON_NORMAL_TABLE_H_

#include <array>
#include <cstdint>

namespace dog::sim {

class NormalTable {
 public:
  // The process-wide table (built once, on first use; C++ guarantees thread-safe init).
  static const NormalTable& Get();
  // A standard normal from the low 16 bits of u16.
  float Sample(uint32_t u16) const {
    // Knot coordinate t = (u + 0.5) / 16 in [1/32, 4096 - 1/32]: symmetric, so the mean is 0.
    const uint32_t t32 = 2u * (u16 & 0xFFFFu) + 1u;  // t in units of 1/32
    const uint32_t i = t32 >> 5;
    const float f = static_cast<float>(t32 & 31u) * (1.0f / 32.0f);
    return knots_[i] + f * (knots_[i + 1] - knots_[i]);
  }
  // Four standard normals from one 64-bit random word.
  void Sample4(uint64_t bits, float out[4]) const {
    out[0] = Sample(static_cast<uint32_t>(bits));
    out[1] = Sample(static_cast<uint32_t>(bits >> 16));
    out[2] = Sample(static_cast<uint32_t>(bits >> 32));
    out[3] = Sample(static_cast<uint32_t>(bits >> 48));
  }

 private:
  NormalTable();
  std::array<float, 4097> knots_;
};

// Inverse of the standard normal CDF for p in (0, 1) (Acklam's rational approximation refined
// by one Halley step; |error| < 1e-12).
double InverseNormalCdf(double p);

}  // namespace dog::sim

#endif  // DOG_SIM_COMMON_NORMAL_TABLE_H_
