#include "client/dogctl/label_truth.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "client/dogctl/annotation_geometry.h"
#include "core/grid/derived.h"
#include "wire/grid_codec.h"

namespace dog::dogctl {
namespace {

constexpr uint8_t kDynamic = static_cast<uint8_t>(CellLabel::kDynamic);
constexpr uint8_t kStatic = static_cast<uint8_t>(CellLabel::kStatic);

// Appends one ground-truth object over `cells` with `footprint` (pixels).
void AddObject(const Grid& grid, uint32_t id, std::span<const int> cells, double heading_rad,
               std::span<const PixelPoint> footprint, v1::GroundTruth& truth) {
  const GridGeometry& g = grid.geometry();
  double cx = 0, cy = 0, vx = 0, vy = 0;
  for (int i : cells) {
    cx += g.CellCenterX(i % g.cols);
    cy += g.CellCenterY(i / g.cols);
    vx += grid.plane(Channel::kVelX)[i];
    vy += grid.plane(Channel::kVelY)[i];
  }
  const double k = cells.empty() ? 1.0 : static_cast<double>(cells.size());
  v1::GroundTruthObject* object = truth.add_objects();
  object->set_id(id);
  object->set_object_class(v1::OBJECT_CLASS_UNSPECIFIED);
  object->mutable_pose()->set_x_m(cx / k);
  object->mutable_pose()->set_y_m(cy / k);
  object->mutable_pose()->set_yaw_rad(heading_rad);
  object->mutable_velocity()->set_vx_mps(vx / k);
  object->mutable_velocity()->set_vy_mps(vy / k);
  object->set_moving(true);
  std::vector<Point2> world;
  for (const PixelPoint& p : footprint) world.push_back(PixelToWorld(g, p));
  double twice_area = 0;
  for (std::size_t i = 0, j = world.size() - 1; i < world.size(); j = i++) {
    twice_area += world[j].x * world[i].y - world[i].x * world[j].y;
  }
  if (twice_area < 0) std::reverse(world.begin(), world.end());
  for (const Point2& w : world) {
    v1::Point2D* p = object->add_footprint();
    p->set_x_m(w.x);
    p->set_y_m(w.y);
  }
}

void SetPlanes(const Grid& grid, uint64_t frame_index, const std::vector<uint8_t>& labels,
               const std::vector<float>& heading, v1::GroundTruth& truth) {
  truth.set_frame_index(frame_index);
  truth.set_rows(grid.rows());
  truth.set_cols(grid.cols());
  truth.set_cell_class(std::string(labels.begin(), labels.end()));
  wire::SetPlane(heading, PlaneDtype::kFloat32, truth.mutable_heading());
}

}  // namespace

v1::GroundTruth TruthFromRegions(const Grid& grid, uint64_t frame_index,
                                 std::span<const Region> regions, const TruthOptions& options) {
  const std::size_t n = grid.cell_count();
  std::vector<uint8_t> labels(n, 0);
  std::vector<uint8_t> occupied(n, 0);
  const auto occ = grid.plane(Channel::kOccMass), free = grid.plane(Channel::kFreeMass);
  for (std::size_t i = 0; i < n; ++i) {
    occupied[i] = PignisticOccupancy(occ[i], free[i]) >= options.occupancy_threshold ? 1 : 0;
    labels[i] = occupied[i] != 0 ? kStatic : 0;
  }
  std::vector<float> heading(n, 0.0f);
  v1::GroundTruth truth;
  uint32_t next_id = 1;
  for (const Region& region : regions) {
    if (region.label != kDynamicLabel) continue;
    const double heading_rad = region.heading_deg.value_or(0) * std::numbers::pi / 180.0;
    std::vector<int> cells;
    for (int i : CellsInPolygon(grid.geometry(), region.polygon)) {
      if (!options.all_cells_in_polygon && occupied[i] == 0) continue;
      labels[i] = kDynamic;
      heading[i] = static_cast<float>(heading_rad);
      cells.push_back(i);
    }
    AddObject(grid, next_id++, cells, heading_rad, region.polygon, truth);
  }
  SetPlanes(grid, frame_index, labels, heading, truth);
  return truth;
}

v1::GroundTruth TruthFromLabels(const Grid& grid, uint64_t frame_index,
                                std::span<const uint8_t> labels,
                                std::span<const uint32_t> cluster_ids,
                                std::span<const DynamicObject> objects) {
  const std::size_t n = grid.cell_count();
  std::vector<uint8_t> out(labels.begin(), labels.end());
  std::vector<float> heading(n, 0.0f);
  std::vector<std::vector<int>> cells(objects.size() + 1);
  for (std::size_t i = 0; i < n; ++i) {
    if (out[i] != kDynamic) continue;
    const uint32_t id = cluster_ids[i];
    if (id == 0 || id > objects.size()) continue;
    const DynamicObject& o = objects[id - 1];
    heading[i] = static_cast<float>(o.heading_cnn_rad.value_or(o.heading_velocity_rad));
    cells[id].push_back(static_cast<int>(i));
  }
  v1::GroundTruth truth;
  for (const DynamicObject& o : objects) {
    if (o.id == 0 || o.id > objects.size() || cells[o.id].empty()) continue;
    AddObject(grid, o.id, cells[o.id], o.heading_cnn_rad.value_or(o.heading_velocity_rad),
              CornerPolygon(grid.geometry(), o.hull), truth);
  }
  SetPlanes(grid, frame_index, out, heading, truth);
  return truth;
}

}  // namespace dog::dogctl
