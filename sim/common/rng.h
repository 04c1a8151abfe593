// Deterministic random numbers for the simulator. Two kinds:
//  - CounterRng: a stateless counter-based generator (SplitMix64 finaliser over key ^ counter).
//    Any thread can draw the numbers of any particle in any order and get the same values, so
//    multi-threaded stages are reproducible whatever the thread count.
//  - Rng: a small sequential generator (SplitMix64 stream) for scene generation and the sensor.
// Both are bit-exact across platforms (no std:: distributions, whose output is
// implementation-defined). Neither is thread-safe as an object; CounterRng is const and may be
// shared.
#ifndef DOG_SIM_COMMON_RNG_H_
#define DOG_SIM_COMMON_RNG_H_

#include <cstdint>

namespace dog::sim {

// SplitMix64 finaliser: a bijective 64-bit mix with good avalanche.
inline uint64_t Mix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Key for a stream: (seed, purpose, frame) -> 64-bit key.
inline uint64_t StreamKey(uint64_t seed, uint64_t purpose, uint64_t frame) {
  return Mix64(Mix64(seed ^ (purpose * 0xD1B54A32D192ED03ull)) + frame);
}

class CounterRng {
 public:
  explicit CounterRng(uint64_t key) : key_(key) {}
  // 64 random bits for `counter`.
  uint64_t Bits(uint64_t counter) const { return Mix64(key_ ^ (counter * 0x9E3779B97F4A7C15ull)); }
  // Uniform in [0, 1) from the top 24 bits of a 32-bit word.
  static float ToUnitFloat(uint32_t bits) {
    return static_cast<float>(bits >> 8) * (1.0f / 16777216.0f);
  }

 private:
  uint64_t key_;
};

class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(Mix64(seed)) {}
  uint64_t NextBits() {
    state_ += 0x9E3779B97F4A7C15ull;
    uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1) with 53 bits.
  double Uniform() { return static_cast<double>(NextBits() >> 11) * (1.0 / 9007199254740992.0); }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [lo, hi] (inclusive); hi >= lo.
  int64_t UniformInt(int64_t lo, int64_t hi);
  bool Bernoulli(double p) { return Uniform() < p; }
  // Standard normal (Box-Muller, no caching so the stream position is simple to reason about).
  double Normal();
  double Normal(double mean, double stddev) { return mean + stddev * Normal(); }
  // Exponential with the given rate (> 0).
  double Exponential(double rate);
  // A new independent generator derived from this one's next output.
  Rng Fork() { return Rng(NextBits()); }

 private:
  uint64_t state_;
};

}  // namespace dog::sim

#endif  // DOG_SIM_COMMON_RNG_H_
