// Particle-filter dynamic occupancy grid after Nuss et al. 2018 ("A random finite set approach
// for dynamic occupancy grid maps with real-time application", IJRR), thesis §2.2.2.
//
// One Step() per measurement grid runs, in order:
//   1. ego-motion compensation: the grid origin moves by whole cells; particle positions and the
//      retained free masses shift with it (cells that enter the grid start unknown);
//   2. prediction: constant velocity, x += v T + noise, v += noise (Gaussian, per axis), weight
//      *= p_S; particles that leave the grid are dropped;
//   3. assignment: stable counting sort of the particles by cell;
//   4. occupancy prediction: m_O,p = min(sum of predicted weights, 1),
//      m_F,p = min(alpha * m_F,k-1, 1 - m_O,p) (free-space ageing);
//   5. Dempster-Shafer combination with the measurement masses -> posterior m_O, m_F;
//   6. newborn/persistent split: rho_B = m_O p_B (1 - m_O,p) / (m_O,p + p_B (1 - m_O,p)),
//      rho_P = m_O - rho_B;
//   7. persistent weight update and normalisation: w *= rho_P / sum_cell(w) (the measurement
//      likelihood is uniform over velocity: a lidar measures no velocity);
//   8. velocity moments of the persistent particles per cell: weighted mean, variances and
//      covariance (two-pass, double accumulation, variances clamped >= 0, |cov| <= sqrt(vx vy));
//      cells with persistent mass < kMinMomentMass report 0 velocity and 0 (co)variance;
//   9. birth: nu_b newborn particles spread over cells in proportion to rho_B (deterministic
//      systematic allocation), uniform position in the cell, velocity ~ N(0, sigma_b^2) per axis,
//      weight rho_B / count;
//  10. systematic resampling of persistent + newborn particles back to nu particles of equal
//      weight.
// Output: a dog::Grid with m(O) = posterior m_O, m(F) = posterior m_F and the moments.
//
// Threading: stages run data-parallel on the ThreadPool; results do not depend on the thread
// count. The filter itself is not thread-safe (one Step at a time).
#ifndef DOG_SIM_FILTER_PARTICLE_FILTER_H_
#define DOG_SIM_FILTER_PARTICLE_FILTER_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/grid/grid.h"
#include "sim/common/thread_pool.h"
#include "sim/filter/particles.h"
#include "sim/sensor/inverse_sensor_model.h"

namespace dog::sim {

struct DogFilterParams {
  // Nuss et al. 2018: nu = 2e6 persistent and nu_b = 2e5 newborn particles, p_S = 0.99,
  // p_B = 0.02. Noise values as in the open reference implementation of the method.
  int persistent_particles = 2'000'000;
  int newborn_particles = 200'000;
  float persistence_prob = 0.99f;           // p_S
  float birth_prob = 0.02f;                 // p_B
  float process_noise_position_m = 0.02f;   // 1-sigma per axis per 0.1 s (scaled by sqrt(T/0.1))
  float process_noise_velocity_mps = 0.8f;  // 1-sigma per axis per 0.1 s (scaled by sqrt(T/0.1))
  float birth_velocity_std_mps = 10.0f;     // sigma_b of newborn velocities, per axis
  float freespace_discount = 0.9f;          // alpha per 0.1 s (alpha^(T/0.1) for other T)
  uint64_t seed = 1;
};

// INVALID_ARGUMENT naming the parameter when out of range.
absl::Status CheckDogFilterParams(const DogFilterParams& p);

// Wall-clock milliseconds of the last Step's stages.
struct DogStageTimes {
  double predict_ms = 0.0;   // ego-motion compensation + prediction
  double assign_ms = 0.0;    // counting sort by cell
  double update_ms = 0.0;    // mass prediction, DS update, split, weight normalisation
  double moments_ms = 0.0;   // velocity mean / variance / covariance
  double birth_ms = 0.0;     // newborn allocation and initialisation
  double resample_ms = 0.0;  // systematic resampling
  double total_ms() const {
    return predict_ms + assign_ms + update_ms + moments_ms + birth_ms + resample_ms;
  }
};

// Persistent mass below which a cell's velocity moments are reported as 0.
inline constexpr double kMinMomentMass = 1e-4;

class ParticleDogFilter {
  struct Key {
    explicit Key() = default;
  };

 public:
  // Use Create(); the key keeps construction private.
  ParticleDogFilter(Key, const DogFilterParams& params, const GridGeometry& geometry,
                    ThreadPool* pool);
  // `pool` is not owned and must outlive the filter. INVALID_ARGUMENT for bad parameters or
  // geometry.
  static absl::StatusOr<std::unique_ptr<ParticleDogFilter>> Create(const DogFilterParams& params,
                                                                   const GridGeometry& geometry,
                                                                   ThreadPool* pool);

  // One filter cycle with measurement `z` taken dt seconds after the previous one. z.geometry
  // must have this filter's rows/cols/cell size, and its origin must differ from the previous
  // step's by whole cells (INVALID_ARGUMENT otherwise). Writes every channel of `out` (resized to
  // the geometry) and, when non-null, the stage times.
  absl::Status Step(const MeasurementGrid& z, double dt, Grid* out, DogStageTimes* times);

  uint64_t steps() const { return steps_; }
  const DogFilterParams& params() const { return params_; }
  // Persistent particles after the last resampling (grid-local frame, see particles.h).
  const ParticleArrays& particles() const { return particles_; }
  // Bytes held by particle and cell buffers.
  size_t memory_bytes() const;

 private:
  void Predict(double dt, int shift_cols, int shift_rows);
  void ShiftFreeMass(int shift_cols, int shift_rows);
  void UpdateAndMoments(const MeasurementGrid& z, double dt, Grid* out, double* update_ms,
                        double* moments_ms);
  void Birth();

  DogFilterParams params_;
  GridGeometry geometry_;  // origin of the last step
  ThreadPool* pool_;
  uint64_t steps_ = 0;

  ParticleArrays particles_;  // persistent (after resampling; predicted in place)
  ParticleArrays sorted_;     // persistent, sorted by cell, after the weight update
  ParticleArrays newborn_;
  std::vector<int32_t> cell_start_;
  std::vector<int32_t> sort_scratch_;
  std::vector<float> free_prev_;  // posterior m(F) of the last step, per cell
  std::vector<float> rho_b_;      // newborn mass per cell (this step)
  std::vector<float> mu_;         // weight normalisation per cell (this step)
  int64_t alive_ = 0;             // persistent particles on the grid after assignment
};

}  // namespace dog::sim

#endif  // DOG_SIM_FILTER_PARTICLE_FILTER_H_
