#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#include "core/objects/clustering.h"

namespace dog::objects_internal {

DynamicCellClusters DbscanClustersSparse(const GridGeometry& geometry,
                                         std::span<const uint8_t> labels,
                                         const ClusterParams& params) {
  const int rows = geometry.rows;
  const int cols = geometry.cols;
  const std::size_t n = labels.size();
  constexpr auto kDynamic = static_cast<uint8_t>(CellLabel::kDynamic);
  const std::vector<CellOffset> offsets = NeighbourhoodOffsets(params.eps_cells);
  // Cells at least `reach` from every edge have all their neighbours inside the grid: they take
  // the offsets as index deltas, in the same order, without bounds checks.
  int reach = 0;
  std::vector<std::ptrdiff_t> deltas;
  deltas.reserve(offsets.size());
  for (const CellOffset& o : offsets) {
    reach = std::max({reach, o.drow, o.dcol});
    deltas.push_back(static_cast<std::ptrdiff_t>(o.drow) * cols + o.dcol);
  }
  // Calls visit(q) for every neighbour q of `cell` that is dynamic, itself included, in offset
  // order, until visit returns true.
  auto for_each_dynamic_neighbour = [&](int cell, auto&& visit) {
    const int r = cell / cols;
    const int c = cell % cols;
    if (r >= reach && r < rows - reach && c >= reach && c < cols - reach) {
      for (const std::ptrdiff_t d : deltas) {
        const int q = static_cast<int>(cell + d);
        if (labels[q] == kDynamic && visit(q)) return;
      }
      return;
    }
    for (const CellOffset& o : offsets) {
      const int rr = r + o.drow;
      const int cc = c + o.dcol;
      if (rr < 0 || rr >= rows || cc < 0 || cc >= cols) continue;
      const int q = rr * cols + cc;
      if (labels[q] == kDynamic && visit(q)) return;
    }
  };

  // Dynamic cells in row-major order and, for each, whether it is a core cell (at least min_pts
  // dynamic cells within eps, itself included).
  DynamicCellClusters out;
  std::vector<int>& dynamic_cells = out.cells;
  ForEachMatch(
      labels, [](uint8_t label) { return label == kDynamic; },
      [&](std::size_t i) { dynamic_cells.push_back(static_cast<int>(i)); });
  // ids doubles as the core flags until a cell is assigned: kCore marks an unassigned core
  // cell, 0 an unassigned non-core cell, anything else a cluster id. Only dynamic cells are
  // ever read (every neighbour visit checks the label first), so only they are initialised.
  constexpr uint32_t kCore = std::numeric_limits<uint32_t>::max();
  const std::unique_ptr<uint32_t[]> scratch = std::make_unique_for_overwrite<uint32_t[]>(n);
  const std::span<uint32_t> ids(scratch.get(), n);
  for (const int cell : dynamic_cells) ids[cell] = 0;
  for (const int cell : dynamic_cells) {
    int count = 0;
    for_each_dynamic_neighbour(cell, [&](int) {
      if (++count < params.min_pts) return false;
      ids[cell] = kCore;
      return true;
    });
  }

  uint32_t cluster = 0;
  std::vector<int> frontier;
  for (const int seed : dynamic_cells) {
    if (ids[seed] != kCore) continue;  // not core, or already in a cluster
    ids[seed] = ++cluster;
    frontier.assign(1, seed);
    while (!frontier.empty()) {
      const int cell = frontier.back();
      frontier.pop_back();
      for_each_dynamic_neighbour(cell, [&](int q) {
        if (ids[q] == kCore) {
          ids[q] = cluster;  // core: joins and expands the cluster
          frontier.push_back(q);
        } else if (ids[q] == 0) {
          ids[q] = cluster;  // border: the first cluster to reach it keeps it
        }
        return false;
      });
    }
  }
  RelabelByFirstCell(ids, cluster, dynamic_cells);
  out.ids.reserve(dynamic_cells.size());
  for (const int cell : dynamic_cells) out.ids.push_back(ids[cell]);
  return out;
}

std::vector<uint32_t> DbscanClusters(const GridGeometry& geometry, std::span<const uint8_t> labels,
                                     const ClusterParams& params) {
  return ToDense(DbscanClustersSparse(geometry, labels, params), labels.size());
}

}  // namespace dog::objects_internal
