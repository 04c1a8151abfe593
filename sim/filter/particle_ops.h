// Data-parallel building blocks of the particle filter, on ParticleArrays. Every function gives
// the same result whatever the pool's thread count (fixed chunking or order-independent
// algorithms), which keeps recordings reproducible.
#ifndef DOG_SIM_FILTER_PARTICLE_OPS_H_
#define DOG_SIM_FILTER_PARTICLE_OPS_H_

#include <cstdint>
#include <vector>

#include "sim/common/thread_pool.h"
#include "sim/filter/particles.h"

namespace dog::sim {

// Stable counting sort of `in` (cell indices in [0, cells], `cells` = off-grid bucket) into
// `out` (resized; no cell array). `cell_start` receives cells + 2 offsets: particles of cell c
// are out[cell_start[c] .. cell_start[c + 1]); cell_start[cells] is the number of particles on
// the grid. `scratch` is reused between calls.
void CountingSortByCell(const ParticleArrays& in, int32_t cells, ParticleArrays& out,
                        std::vector<int32_t>& cell_start, std::vector<int32_t>& scratch,
                        ThreadPool& pool);

// Systematic resampling of the concatenation (a[0 .. a_count), b[0 .. b_count)) into exactly
// `n` particles in `out` (resized, with a cell array left unset), each of weight total / n.
// `offset` in [0, 1) is the single uniform draw. Returns the total weight (0: nothing drawn,
// `out` keeps n particles copied from `a` with weight 0).
double SystematicResample(const ParticleArrays& a, int64_t a_count, const ParticleArrays& b,
                          int64_t b_count, int64_t n, double offset, ParticleArrays& out,
                          ThreadPool& pool);

// Number of fixed chunks used by order-sensitive reductions.
inline constexpr int kReductionChunks = 64;

}  // namespace dog::sim

#endif  // DOG_SIM_FILTER_PARTICLE_OPS_H_
