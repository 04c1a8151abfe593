#include "client/dogctl/auto_filter.h"

#include <cmath>
#include <cstdlib>

#include "core/grid/derived.h"

namespace dog::dogctl {

std::vector<ClusterStats> ClusterStatistics(const Grid& grid, std::span<const uint32_t> cluster_ids,
                                            const AutoFilter& filter) {
  if (cluster_ids.size() != grid.cell_count()) std::abort();
  uint32_t count = 0;
  for (uint32_t id : cluster_ids) count = std::max(count, id);
  struct Sums {
    double norm = 0, maha = 0, vx = 0, vy = 0;
    int cells = 0;
  };
  std::vector<Sums> sums(count + 1);
  const auto vx = grid.plane(Channel::kVelX), vy = grid.plane(Channel::kVelY);
  const auto var_x = grid.plane(Channel::kVarVx), var_y = grid.plane(Channel::kVarVy);
  const auto cov = grid.plane(Channel::kCovVxy);
  for (std::size_t i = 0; i < cluster_ids.size(); ++i) {
    const uint32_t id = cluster_ids[i];
    if (id == 0) continue;
    Sums& s = sums[id];
    s.norm += std::hypot(NormalizedVelocity(vx[i], var_x[i]), NormalizedVelocity(vy[i], var_y[i]));
    s.maha += std::sqrt(MahalanobisSquared(vx[i], vy[i], var_x[i], var_y[i], cov[i]));
    s.vx += vx[i];
    s.vy += vy[i];
    ++s.cells;
  }
  std::vector<ClusterStats> stats;
  for (uint32_t id = 1; id <= count; ++id) {
    const Sums& s = sums[id];
    if (s.cells == 0) continue;
    ClusterStats c;
    c.id = id;
    c.cells = s.cells;
    c.mean_normalized_velocity = s.norm / s.cells;
    c.mean_mahalanobis = s.maha / s.cells;
    c.speed_mps = std::hypot(s.vx / s.cells, s.vy / s.cells);
    c.p = c.mean_mahalanobis * c.speed_mps;
    c.kept = c.cells >= filter.min_cluster_cells &&
             c.mean_normalized_velocity >= filter.min_normalized_velocity && c.p >= filter.min_p;
    stats.push_back(c);
  }
  return stats;
}

void SuppressClusters(std::span<const ClusterStats> stats, std::span<const uint32_t> cluster_ids,
                      std::span<uint8_t> labels) {
  uint32_t count = 0;
  for (const ClusterStats& s : stats) count = std::max(count, s.id);
  std::vector<uint8_t> drop(count + 1, 0);
  for (const ClusterStats& s : stats) drop[s.id] = s.kept ? 0 : 1;
  for (std::size_t i = 0; i < cluster_ids.size() && i < labels.size(); ++i) {
    const uint32_t id = cluster_ids[i];
    if (id != 0 && id <= count && drop[id] != 0) {
      labels[i] = static_cast<uint8_t>(CellLabel::kStatic);
    }
  }
}

}  // namespace dog::dogctl
