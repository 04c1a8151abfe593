#include "core/objects/objects.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_format.h"
#include "core/objects/clustering.h"
#include "core/objects/hull.h"

namespace dog {
namespace {

// A violated precondition of a non-Status function is a programming error of the caller.
void Require(bool condition, const char* function, const char* what) {
  if (!condition) {
    std::fprintf(stderr, "%s: precondition violated: %s\n", function, what);
    std::abort();
  }
}

struct Accumulator {
  DynamicObject object;
  double sum_col = 0.0;
  double sum_row = 0.0;
  double sum_vx = 0.0;
  double sum_vy = 0.0;
};

}  // namespace

absl::Status CheckClusterParams(const ClusterParams& params) {
  if (!std::isfinite(params.eps_cells) || params.eps_cells <= 0.0f ||
      params.eps_cells > kMaxClusterEpsCells) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "eps_cells is %g, expected a value in (0, %g]", params.eps_cells, kMaxClusterEpsCells));
  }
  if (params.min_pts < 1) {
    return absl::InvalidArgumentError(
        absl::StrFormat("min_pts is %d, expected >= 1", params.min_pts));
  }
  return absl::OkStatus();
}

namespace {

// INVALID_ARGUMENT for the inputs ClusterDynamicCells(Sparse) refuse.
absl::Status CheckClusterInputs(const GridGeometry& geometry, std::span<const uint8_t> labels,
                                const ClusterParams& params) {
  if (absl::Status status = CheckClusterParams(params); !status.ok()) return status;
  if (geometry.rows < 1 || geometry.rows > kMaxGridDim || geometry.cols < 1 ||
      geometry.cols > kMaxGridDim) {
    return absl::InvalidArgumentError(
        absl::StrFormat("geometry is %d x %d cells, expected rows and cols in [1, %d]",
                        geometry.rows, geometry.cols, kMaxGridDim));
  }
  if (labels.size() != geometry.cell_count()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "labels has %d elements, expected %d (rows * cols)", labels.size(), geometry.cell_count()));
  }
  return absl::OkStatus();
}

// The objects of the cells that for_each_cell passes to its visitor as (cell, id), cells in
// ascending order and ids nonzero.
template <typename ForEachCell>
std::vector<DynamicObject> ObjectsOfCells(const Grid& grid, ForEachCell&& for_each_cell) {
  const int cols = grid.cols();
  // Objects in order of their first cell; cells are visited in ascending (row-major) order.
  // ClusterDynamicCells numbers clusters 1..K by first cell, so id k is slot k - 1 and a new id
  // is the next one; other numberings go through a map from the first id out of that order on.
  std::vector<Accumulator> acc;
  absl::flat_hash_map<uint32_t, std::size_t> slot_of;
  bool by_first_cell = true;
  for_each_cell([&](std::size_t i, uint32_t id) {
    std::size_t slot = 0;
    if (by_first_cell && id <= acc.size()) {
      slot = id - 1;
    } else if (by_first_cell && id == acc.size() + 1) {
      slot = acc.size();
      acc.emplace_back();
      acc.back().object.id = id;
    } else {
      if (by_first_cell) {
        by_first_cell = false;
        for (std::size_t k = 0; k < acc.size(); ++k) slot_of.emplace(acc[k].object.id, k);
      }
      auto [it, inserted] = slot_of.try_emplace(id, acc.size());
      if (inserted) {
        acc.emplace_back();
        acc.back().object.id = id;
      }
      slot = it->second;
    }
    Accumulator& a = acc[slot];
    const int cell = static_cast<int>(i);
    a.object.cells.push_back(cell);
    a.sum_col += cell % cols;
    a.sum_row += cell / cols;
    // Per cell: a velocity plane still in wire form (Grid::DecodeOnFirstRead) stays undecoded.
    a.sum_vx += grid.value(Channel::kVelX, i);
    a.sum_vy += grid.value(Channel::kVelY, i);
  });

  std::vector<DynamicObject> objects;
  objects.reserve(acc.size());
  for (Accumulator& a : acc) {
    DynamicObject& o = a.object;
    const double count = static_cast<double>(o.cells.size());
    o.centroid = {grid.geometry().CellCenterX(a.sum_col / count),
                  grid.geometry().CellCenterY(a.sum_row / count)};
    o.mean_vx = a.sum_vx / count;
    o.mean_vy = a.sum_vy / count;
    o.heading_velocity_rad = std::atan2(o.mean_vy, o.mean_vx);
    o.hull = CellHullWorld(grid.geometry(), o.cells);
    objects.push_back(std::move(o));
  }
  std::sort(objects.begin(), objects.end(),
            [](const DynamicObject& a, const DynamicObject& b) { return a.id < b.id; });
  return objects;
}

}  // namespace

absl::StatusOr<std::vector<uint32_t>> ClusterDynamicCells(const GridGeometry& geometry,
                                                          std::span<const uint8_t> labels,
                                                          const ClusterParams& params) {
  if (absl::Status status = CheckClusterInputs(geometry, labels, params); !status.ok()) {
    return status;
  }
  if (const auto fast = objects_internal::ConnectedComponentsFastPath(params)) {
    return objects_internal::ConnectedComponentClusters(geometry, labels, *fast);
  }
  return objects_internal::DbscanClusters(geometry, labels, params);
}

absl::StatusOr<DynamicCellClusters> ClusterDynamicCellsSparse(const GridGeometry& geometry,
                                                              std::span<const uint8_t> labels,
                                                              const ClusterParams& params) {
  if (absl::Status status = CheckClusterInputs(geometry, labels, params); !status.ok()) {
    return status;
  }
  if (const auto fast = objects_internal::ConnectedComponentsFastPath(params)) {
    return objects_internal::ToSparse(
        objects_internal::ConnectedComponentClusters(geometry, labels, *fast), labels);
  }
  return objects_internal::DbscanClustersSparse(geometry, labels, params);
}

std::vector<DynamicObject> ExtractObjects(const Grid& grid, std::span<const uint32_t> cluster_ids) {
  Require(cluster_ids.size() == grid.cell_count(), "ExtractObjects",
          "cluster_ids.size() == grid.cell_count()");
  return ObjectsOfCells(grid, [&](auto&& visit) {
    objects_internal::ForEachNonZero(cluster_ids, [&](std::size_t i) { visit(i, cluster_ids[i]); });
  });
}

std::vector<DynamicObject> ExtractObjects(const Grid& grid, const DynamicCellClusters& clusters) {
  Require(clusters.ids.size() == clusters.cells.size(), "ExtractObjects",
          "clusters.ids.size() == clusters.cells.size()");
  const std::size_t n = grid.cell_count();
  return ObjectsOfCells(grid, [&](auto&& visit) {
    int previous = -1;
    for (std::size_t k = 0; k < clusters.cells.size(); ++k) {
      const int cell = clusters.cells[k];
      Require(cell > previous && static_cast<std::size_t>(cell) < n, "ExtractObjects",
              "clusters.cells ascending and inside the grid");
      previous = cell;
      if (clusters.ids[k] != 0) visit(static_cast<std::size_t>(cell), clusters.ids[k]);
    }
  });
}

std::optional<double> MeanHeading(std::span<const int> cells, std::span<const float> sin_plane,
                                  std::span<const float> cos_plane) {
  Require(sin_plane.size() == cos_plane.size(), "MeanHeading",
          "sin_plane.size() == cos_plane.size()");
  if (cells.empty()) return std::nullopt;
  double sum_sin = 0.0;
  double sum_cos = 0.0;
  for (const int cell : cells) {
    Require(cell >= 0 && static_cast<std::size_t>(cell) < sin_plane.size(), "MeanHeading",
            "every cell index is inside the planes");
    sum_sin += sin_plane[cell];
    sum_cos += cos_plane[cell];
  }
  const double count = static_cast<double>(cells.size());
  const double mean_sin = sum_sin / count;
  const double mean_cos = sum_cos / count;
  if (mean_sin == 0.0 && mean_cos == 0.0) return std::nullopt;
  return std::atan2(mean_sin, mean_cos);
}

}  // namespace dog
