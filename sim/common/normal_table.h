// A 65536-entry inverse-CDF table of the standard normal distribution: Sample(u16) returns
// Phi^-1((u16 + 0.5) / 65536). Used for the particle filter's process noise and birth velocities,
// where Box-Muller per particle would dominate the frame time. The tails are truncated at
// |x| <= 4.17 (the quantile of 0.5/65536); mean 0 and variance 1 within 1e-4. Immutable after
// construction; thread-safe to read.
#ifndef DOG_SIM_COMMON_NORMAL_TABLE_H_
#define DOG_SIM_COMMON_NORMAL_TABLE_H_

#include <array>
#include <cstdint>

namespace dog::sim {

class NormalTable {
 public:
  // The process-wide table (built once, on first use; C++ guarantees thread-safe init).
  static const NormalTable& Get();
  float Sample(uint32_t u16) const { return table_[u16 & 0xFFFFu]; }
  // Four standard normals from one 64-bit random word.
  void Sample4(uint64_t bits, float out[4]) const {
    out[0] = table_[bits & 0xFFFFu];
    out[1] = table_[(bits >> 16) & 0xFFFFu];
    out[2] = table_[(bits >> 32) & 0xFFFFu];
    out[3] = table_[(bits >> 48) & 0xFFFFu];
  }

 private:
  NormalTable();
  std::array<float, 65536> table_;
};

// Inverse of the standard normal CDF for p in (0, 1) (Acklam's rational approximation refined
// by one Halley step; |error| < 1e-12).
double InverseNormalCdf(double p);

}  // namespace dog::sim

#endif  // DOG_SIM_COMMON_NORMAL_TABLE_H_
