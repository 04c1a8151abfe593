#include "client/dogctl/truth_planes.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "core/grid/plane_codec.h"
#include "wire/grid_codec.h"

namespace dog::dogctl {

absl::StatusOr<TruthPlanes> TruthFromProto(const v1::GroundTruth& truth, int rows, int cols) {
  const std::size_t cells = static_cast<std::size_t>(rows) * cols;
  if (truth.cell_class().size() != cells) {
    return absl::DataLossError(absl::StrCat("ground_truth.cell_class: expected ", cells, " bytes (",
                                            rows, " x ", cols, "), got ",
                                            truth.cell_class().size()));
  }
  TruthPlanes planes;
  planes.labels.assign(truth.cell_class().begin(), truth.cell_class().end());
  for (std::size_t i = 0; i < cells; ++i) {
    if (planes.labels[i] > 2) {
      return absl::DataLossError(absl::StrCat("ground_truth.cell_class: cell ", i, " is ",
                                              planes.labels[i], "; expected 0, 1 or 2"));
    }
  }
  planes.heading.assign(cells, 0.0f);
  if (truth.has_heading() && !truth.heading().data().empty()) {
    absl::Status s = DecodePlane(wire::ViewOf(truth.heading()), "ground_truth.heading", rows, cols,
                                 planes.heading);
    if (!s.ok()) return absl::DataLossError(s.message());
  }
  return planes;
}

std::vector<eval::TruthObject> TruthObjectsFromProto(const v1::GroundTruth& truth,
                                                     const GridGeometry& geometry) {
  std::vector<eval::TruthObject> objects;
  objects.reserve(truth.objects_size());
  for (const v1::GroundTruthObject& o : truth.objects()) {
    objects.push_back({.row = geometry.RowAt(o.pose().y_m()),
                       .col = geometry.ColAt(o.pose().x_m()),
                       .speed_mps = std::hypot(o.velocity().vx_mps(), o.velocity().vy_mps()),
                       .moving = o.moving()});
  }
  return objects;
}

}  // namespace dog::dogctl
