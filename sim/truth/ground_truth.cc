#include "sim/truth/ground_truth.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/grid/derived.h"

namespace dog::sim {

GroundTruthFrame ComputeGroundTruth(const World& world, const Grid& dog,
                                    const TruthParams& params) {
  const GridGeometry& g = dog.geometry();
  GroundTruthFrame gt;
  gt.frame_index = dog.frame_index;
  gt.rows = g.rows;
  gt.cols = g.cols;
  const size_t cells = g.cell_count();
  gt.cell_class.assign(cells, static_cast<uint8_t>(CellLabel::kFreeOrUnknown));
  gt.heading.assign(cells, 0.0f);
  // Moving footprints rasterised into an id mask (0: none). Pixel (c, r) is the centre of cell
  // (r, c): u = (x - origin_x) / cell - 0.5, v = (origin_y - y) / cell - 0.5.
  cv::Mat mask(g.rows, g.cols, CV_16UC1, cv::Scalar(0));
  constexpr int kShift = 8;
  constexpr double kScale = 1 << kShift;
  const double grid_w = g.cols * g.cell_size_m, grid_h = g.rows * g.cell_size_m;
  std::vector<Vec2> moving_velocity(1, Vec2::Zero());
  for (const Agent& a : world.agents) {
    const Polygon fp = a.Footprint();
    const Bounds b = PolygonBounds(fp);
    if (b.max.x() < g.origin_x_m || b.min.x() > g.origin_x_m + grid_w ||
        b.max.y() < g.origin_y_m - grid_h || b.min.y() > g.origin_y_m) {
      continue;
    }
    const double speed = a.velocity.norm();
    TruthObject o;
    o.id = a.id;
    o.cls = a.cls;
    o.pose = a.pose;
    o.length_m = a.length_m;
    o.width_m = a.width_m;
    o.velocity = a.velocity;
    o.footprint = fp;
    o.moving = speed >= params.dynamic_speed_mps;
    gt.objects.push_back(o);
    if (!o.moving || moving_velocity.size() >= 65535) continue;
    const Polygon dilated = DilatePolygon(fp, params.footprint_margin_m);
    std::vector<cv::Point> pts;
    pts.reserve(dilated.size());
    for (const Vec2& v : dilated) {
      const double u = (v.x() - g.origin_x_m) / g.cell_size_m - 0.5;
      const double w = (g.origin_y_m - v.y()) / g.cell_size_m - 0.5;
      pts.emplace_back(static_cast<int>(std::lround(u * kScale)),
                       static_cast<int>(std::lround(w * kScale)));
    }
    cv::fillConvexPoly(mask, pts, cv::Scalar(static_cast<double>(moving_velocity.size())),
                       cv::LINE_8, kShift);
    moving_velocity.push_back(a.velocity);
  }
  const auto occ = dog.plane(Channel::kOccMass);
  const auto free = dog.plane(Channel::kFreeMass);
  for (int r = 0; r < g.rows; ++r) {
    const uint16_t* m = mask.ptr<uint16_t>(r);
    for (int c = 0; c < g.cols; ++c) {
      const size_t i = static_cast<size_t>(r) * g.cols + c;
      if (PignisticOccupancy(occ[i], free[i]) < params.occupancy_threshold) continue;
      if (m[c] != 0) {
        const Vec2& v = moving_velocity[m[c]];
        gt.cell_class[i] = static_cast<uint8_t>(CellLabel::kDynamic);
        gt.heading[i] = static_cast<float>(std::atan2(v.y(), v.x()));
      } else {
        gt.cell_class[i] = static_cast<uint8_t>(CellLabel::kStatic);
      }
    }
  }
  return gt;
}

}  // namespace dog::sim
