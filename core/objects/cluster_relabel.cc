#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "core/objects/clustering.h"

namespace dog::objects_internal {

std::vector<CellOffset> NeighbourhoodOffsets(float eps_cells) {
  const double eps = eps_cells;
  const double eps2 = eps * eps;  // exact: a float squared fits a double's mantissa
  const int reach = static_cast<int>(eps);
  std::vector<CellOffset> offsets;
  for (int dr = -reach; dr <= reach; ++dr) {
    for (int dc = -reach; dc <= reach; ++dc) {
      if (static_cast<double>(dr * dr + dc * dc) <= eps2) offsets.push_back({dr, dc});
    }
  }
  return offsets;
}

std::optional<FastPath> ConnectedComponentsFastPath(const ClusterParams& params) {
  const double eps = params.eps_cells;
  const double eps2 = eps * eps;
  if (params.min_pts > 2 || params.min_pts < 1 || eps2 < 1.0 || eps2 >= 4.0) return std::nullopt;
  return FastPath{.connectivity = eps2 < 2.0 ? 4 : 8, .min_component = params.min_pts};
}

void RelabelByFirstCell(std::span<uint32_t> ids, uint32_t old_count,
                        std::span<const uint8_t> drop) {
  constexpr uint32_t kUnseen = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> new_id(static_cast<std::size_t>(old_count) + 1, kUnseen);
  new_id[0] = 0;
  for (std::size_t k = 1; k < drop.size() && k <= old_count; ++k) {
    if (drop[k] != 0) new_id[k] = 0;
  }
  uint32_t next = 1;
  // Id 0 stays 0 (new_id[0] == 0), so only the nonzero ids need a look-up.
  ForEachNonZero(ids, [&](std::size_t i) {
    uint32_t& mapped = new_id[ids[i]];
    if (mapped == kUnseen) mapped = next++;
    ids[i] = mapped;
  });
}

void RelabelByFirstCell(std::span<uint32_t> ids, uint32_t old_count, std::span<const int> cells) {
  constexpr uint32_t kUnseen = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> new_id(static_cast<std::size_t>(old_count) + 1, kUnseen);
  new_id[0] = 0;
  uint32_t next = 1;
  for (const int cell : cells) {
    uint32_t& id = ids[static_cast<std::size_t>(cell)];
    uint32_t& mapped = new_id[id];
    if (mapped == kUnseen) mapped = next++;
    id = mapped;
  }
}

}  // namespace dog::objects_internal
