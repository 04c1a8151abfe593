#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/objects/clustering.h"

namespace dog::objects_internal {

DynamicCellClusters ToSparse(std::span<const uint32_t> ids, std::span<const uint8_t> labels) {
  constexpr auto kDynamic = static_cast<uint8_t>(CellLabel::kDynamic);
  DynamicCellClusters out;
  ForEachMatch(
      labels, [](uint8_t label) { return label == kDynamic; },
      [&](std::size_t i) {
        out.cells.push_back(static_cast<int>(i));
        out.ids.push_back(ids[i]);
      });
  return out;
}

std::vector<uint32_t> ToDense(const DynamicCellClusters& clusters, std::size_t cell_count) {
  std::vector<uint32_t> ids(cell_count, 0);
  for (std::size_t k = 0; k < clusters.cells.size(); ++k) {
    ids[static_cast<std::size_t>(clusters.cells[k])] = clusters.ids[k];
  }
  return ids;
}

}  // namespace dog::objects_internal
