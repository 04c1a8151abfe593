#include "sim/dogsim/report.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/baseline/nuss_baseline.h"
#include "core/grid/derived.h"
#include "sim/dogsim/render.h"

namespace dog::sim {
namespace {

constexpr double kBin = 0.05;
constexpr int kBins = 400;  // distances 0 .. 20, last bin open

void FillPolygon(cv::Mat& mask, const GridGeometry& g, const Polygon& poly, uint8_t value) {
  std::vector<cv::Point> pts;
  for (const Vec2& v : poly) {
    const double u = (v.x() - g.origin_x_m) / g.cell_size_m - 0.5;
    const double w = (g.origin_y_m - v.y()) / g.cell_size_m - 0.5;
    pts.emplace_back(static_cast<int>(std::lround(u * 256)),
                     static_cast<int>(std::lround(w * 256)));
  }
  cv::fillConvexPoly(mask, pts, cv::Scalar(value), cv::LINE_8, 8);
}

}  // namespace

absl::StatusOr<QualityReport> EvaluateScenario(const SimulatorConfig& config, int frames,
                                               const std::string& panel_path, int panel_frame) {
  absl::StatusOr<std::unique_ptr<Simulator>> sim = Simulator::Create(config);
  if (!sim.ok()) return sim.status();
  SimFrame frame = (*sim)->NewFrame();
  QualityReport rep;
  rep.scenario = config.scenario;
  rep.seed = config.seed;
  rep.frames = frames;
  std::vector<double> dyn_hist(kBins, 0.0), stat_hist(kBins, 0.0);
  double occupied = 0, dynamic = 0;
  double fp_cause[4] = {0, 0, 0, 0};
  double fn_slow = 0, fn_vru = 0, fn_total = 0;
  const size_t cells = static_cast<size_t>(config.rows) * config.cols;
  std::vector<float> dist(cells);
  std::vector<uint8_t> labels(cells);
  double sim_ms = 0;
  const BaselineParams bp;
  for (int f = 0; f < frames; ++f) {
    const auto t0 = std::chrono::steady_clock::now();
    if (absl::Status s = (*sim)->Next(&frame); !s.ok()) return s;
    sim_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const Grid& g = frame.grid;
    if (absl::Status s = ClassifyBaseline(g, bp, labels, dist); !s.ok()) return s;
    // Cause masks: 1 vegetation, 2 structure, 3 parked/standing; moving objects: 1 slow, 2 fast,
    // +4 for vulnerable road users.
    const GridGeometry& geo = g.geometry();
    cv::Mat cause(geo.rows, geo.cols, CV_8UC1, cv::Scalar(0));
    cv::Mat mover(geo.rows, geo.cols, CV_8UC1, cv::Scalar(0));
    const World& w = (*sim)->world();
    for (const StaticObstacle& s : w.statics) {
      FillPolygon(cause, geo, DilatePolygon(s.polygon, 0.3),
                  s.kind == StaticKind::kVegetation ? 1 : 2);
    }
    for (const Agent& a : w.agents) {
      const bool moving = a.velocity.norm() >= config.truth.dynamic_speed_mps;
      const Polygon fp = DilatePolygon(a.Footprint(), 0.3);
      if (!moving) {
        FillPolygon(cause, geo, fp, 3);
      } else {
        const bool vru = a.cls == AgentClass::kPedestrian || a.cls == AgentClass::kCyclist;
        FillPolygon(mover, geo, fp,
                    static_cast<uint8_t>((a.velocity.norm() < 2.0 ? 1 : 2) + (vru ? 4 : 0)));
      }
    }
    for (size_t i = 0; i < cells; ++i) {
      const uint8_t t = frame.truth.cell_class[i];
      if (t == static_cast<uint8_t>(CellLabel::kFreeOrUnknown)) continue;
      ++occupied;
      const bool is_dyn = t == static_cast<uint8_t>(CellLabel::kDynamic);
      const int bin = std::min(kBins - 1, static_cast<int>(dist[i] / kBin));
      (is_dyn ? dyn_hist : stat_hist)[bin] += 1;
      if (is_dyn) ++dynamic;
      const bool pred = labels[i] == static_cast<uint8_t>(CellLabel::kDynamic);
      const int r = static_cast<int>(i / geo.cols), c = static_cast<int>(i % geo.cols);
      if (pred && !is_dyn) {
        const uint8_t k = cause.at<uint8_t>(r, c);
        fp_cause[k == 1 ? 0 : k == 2 ? 1 : k == 3 ? 2 : 3] += 1;
      } else if (!pred && is_dyn) {
        const uint8_t m = mover.at<uint8_t>(r, c);
        ++fn_total;
        if ((m & 3) == 1) ++fn_slow;
        if (m & 4) ++fn_vru;
      }
    }
    if (!panel_path.empty() && f == panel_frame) {
      if (absl::Status s = WritePng(panel_path, RenderPanel(g, labels, frame.truth, 400));
          !s.ok()) {
        return s;
      }
    }
  }
  rep.frames_per_s = frames / std::max(1e-9, sim_ms / 1000.0);
  rep.occupied_cells_per_frame = occupied / std::max(1, frames);
  rep.dynamic_fraction = dynamic / std::max(1.0, occupied);
  // Threshold sweep: cells with distance >= threshold are "dynamic".
  std::vector<double> dyn_above(kBins + 1, 0.0), stat_above(kBins + 1, 0.0);
  for (int b = kBins - 1; b >= 0; --b) {
    dyn_above[b] = dyn_above[b + 1] + dyn_hist[b];
    stat_above[b] = stat_above[b + 1] + stat_hist[b];
  }
  auto confusion_at = [&](int b) {
    Confusion c;
    c.tp = dyn_above[b];
    c.fn = dynamic - c.tp;
    c.fp = stat_above[b];
    c.tn = (occupied - dynamic) - c.fp;
    return c;
  };
  rep.at_default = confusion_at(static_cast<int>(std::lround(3.0 / kBin)));
  double best_f1 = -1;
  for (int b = 0; b < kBins; ++b) {
    const Confusion c = confusion_at(b);
    if (c.f1() > best_f1) {
      best_f1 = c.f1();
      rep.best_threshold = b * kBin;
      rep.at_best = c;
    }
  }
  const double fp_total = fp_cause[0] + fp_cause[1] + fp_cause[2] + fp_cause[3];
  const double fpd = std::max(1.0, fp_total);
  rep.fp_vegetation = fp_cause[0] / fpd;
  rep.fp_structure = fp_cause[1] / fpd;
  rep.fp_parked = fp_cause[2] / fpd;
  rep.fp_other = fp_cause[3] / fpd;
  rep.fn_slow = fn_slow / std::max(1.0, fn_total);
  rep.fn_vru = fn_vru / std::max(1.0, fn_total);
  return rep;
}

}  // namespace dog::sim
