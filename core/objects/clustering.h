// The two clustering paths behind ClusterDynamicCells (objects.h), exposed so tests can check
// that they agree wherever the fast path is taken. Inputs are assumed checked by the caller
// (CheckClusterParams, labels.size() == rows * cols); both return one cluster id per cell,
// 0 = noise / not dynamic, ids 1..K numbered by each cluster's first cell in row-major order.
// Stateless and thread-safe.
#ifndef DOG_CORE_OBJECTS_CLUSTERING_H_
#define DOG_CORE_OBJECTS_CLUSTERING_H_

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "core/grid/grid.h"
#include "core/objects/objects.h"

namespace dog::objects_internal {

// Cell offsets (drow, dcol) of the eps neighbourhood, the cell itself included: every offset
// with drow^2 + dcol^2 <= eps^2, evaluated exactly (eps^2 in double is exact for a float eps).
struct CellOffset {
  int drow;
  int dcol;
};
std::vector<CellOffset> NeighbourhoodOffsets(float eps_cells);

// When DBSCAN over grid cells equals connected components of the dynamic cells, the pixel
// connectivity (4 or 8) to use; nullopt otherwise.
//
// Exact condition: 1 <= eps^2 < 4 and min_pts <= 2.
//  * With 1 <= eps^2 < 2 the eps neighbourhood is the 4-neighbourhood, with 2 <= eps^2 < 4 the
//    8-neighbourhood (the next offsets, (0, +-2) and (+-2, 0), are at distance 2).
//  * min_pts == 1: every dynamic cell is a core cell, so clusters are exactly the connected
//    components of the neighbourhood graph and there is no noise.
//  * min_pts == 2: a cell is core iff it has at least one dynamic neighbour. There are then no
//    border cells (a non-core cell has no dynamic neighbour, so no core cell within eps); cells
//    of a component with >= 2 cells are all core and form one cluster, and singleton components
//    are noise. So clusters are the components of size >= 2.
//  * min_pts >= 3 (or eps >= 2): core-ness depends on neighbour counts and border cells can join
//    either of two clusters, which components cannot express; eps < 1 has no neighbours.
struct FastPath {
  int connectivity;   // 4 or 8
  int min_component;  // smallest component size that is a cluster (1 or 2)
};
std::optional<FastPath> ConnectedComponentsFastPath(const ClusterParams& params);

// Sequential DBSCAN (Ester et al. 1996) on the grid: cells are visited in row-major order; an
// unassigned core cell seeds a cluster that grows breadth-first through core cells, and a border
// cell joins the first cluster that reaches it, i.e. the one whose seed comes first in row-major
// order among those with a core cell within eps. O(N * k) for N dynamic cells and k offsets.
std::vector<uint32_t> DbscanClusters(const GridGeometry& geometry, std::span<const uint8_t> labels,
                                     const ClusterParams& params);
// The same clusters in sparse form. Its scratch plane of rows * cols ids is left uninitialised
// except at the dynamic cells, the only cells it reads.
DynamicCellClusters DbscanClustersSparse(const GridGeometry& geometry,
                                         std::span<const uint8_t> labels,
                                         const ClusterParams& params);

// Conversions between the dense plane of ids and the sparse form. ToSparse gathers the ids of
// the cells labelled dynamic; ToDense scatters into a zeroed plane of `cell_count` ids.
DynamicCellClusters ToSparse(std::span<const uint32_t> ids, std::span<const uint8_t> labels);
std::vector<uint32_t> ToDense(const DynamicCellClusters& clusters, std::size_t cell_count);

// Connected components of the dynamic cells (OpenCV, `path.connectivity`), components smaller
// than path.min_component dropped as noise.
std::vector<uint32_t> ConnectedComponentClusters(const GridGeometry& geometry,
                                                 std::span<const uint8_t> labels,
                                                 const FastPath& path);

// Calls visit(i) for every i with match(values[i]), in ascending order. Each block of one cache
// line is first tested as a whole (an OR of match over the block, which the compiler vectorises),
// so blocks without a match — most of a frame's labels and cluster ids — cost little more than
// reading them.
template <typename T, typename Match, typename Visit>
void ForEachMatch(std::span<const T> values, Match match, Visit&& visit) {
  constexpr std::size_t kBlock = 64 / sizeof(T);
  const std::size_t n = values.size();
  const T* p = values.data();
  std::size_t i = 0;
  for (; i + kBlock <= n; i += kBlock) {
    // A byte-wide accumulator keeps the OR in the values' own lanes (an int one made the
    // compiler widen every byte of the block first).
    unsigned char any = 0;
    for (std::size_t k = 0; k < kBlock; ++k) any |= static_cast<unsigned char>(match(p[i + k]));
    if (any == 0) continue;
    for (std::size_t k = 0; k < kBlock; ++k) {
      if (match(p[i + k])) visit(i + k);
    }
  }
  for (; i < n; ++i) {
    if (match(p[i])) visit(i);
  }
}

// Calls visit(i) for every nonzero id, in ascending order (ForEachMatch).
template <typename Visit>
void ForEachNonZero(std::span<const uint32_t> ids, Visit&& visit) {
  ForEachMatch(
      ids, [](uint32_t id) { return id != 0; }, visit);
}

// Renumbers cluster ids in place so that ids are 1..K by first cell in row-major order; ids
// flagged in `drop` (indexed by old id, nonzero = drop) become 0. Every id must be <= old_count.
void RelabelByFirstCell(std::span<uint32_t> ids, uint32_t old_count,
                        std::span<const uint8_t> drop = {});
// The same for ids that are nonzero only at `cells` (ascending cell indices, e.g. the dynamic
// cells): only those are visited, not the whole grid.
void RelabelByFirstCell(std::span<uint32_t> ids, uint32_t old_count, std::span<const int> cells);

}  // namespace dog::objects_internal

#endif  // DOG_CORE_OBJECTS_CLUSTERING_H_
