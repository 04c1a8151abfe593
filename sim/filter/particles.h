// Structure-of-arrays particle storage for the DOG particle filter. Positions are grid-local
// metres: x = world_x - origin_x (grows with the column index), y = origin_y - world_y (grows
// with the row index), so cell (row, col) = (floor(y / cell), floor(x / cell)). Velocities are
// world-frame m/s (vx along world +x, vy along world +y). Weights are Dempster-Shafer occupied
// mass carried by the particle (the masses of a cell's particles sum to its persistent mass).
// Plain data; not thread-safe.
#ifndef DOG_SIM_FILTER_PARTICLES_H_
#define DOG_SIM_FILTER_PARTICLES_H_

#include <cstddef>
#include <cstdint>
#include <vector>

namespace dog::sim {

struct ParticleArrays {
  std::vector<float> x, y, vx, vy, w;
  std::vector<int32_t> cell;  // predicted cell index; == cell_count for particles off the grid

  size_t size() const { return x.size(); }
  void Resize(size_t n, bool with_cell) {
    x.resize(n);
    y.resize(n);
    vx.resize(n);
    vy.resize(n);
    w.resize(n);
    cell.resize(with_cell ? n : 0);
  }
  size_t bytes() const {
    return (x.capacity() + y.capacity() + vx.capacity() + vy.capacity() + w.capacity()) *
               sizeof(float) +
           cell.capacity() * sizeof(int32_t);
  }
};

}  // namespace dog::sim

#endif  // DOG_SIM_FILTER_PARTICLES_H_
