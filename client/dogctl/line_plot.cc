#include "client/dogctl/line_plot.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "opencv2/imgproc.hpp"

namespace dog::dogctl {
namespace {

const cv::Scalar kColours[] = {{180, 119, 31},  {14, 127, 255}, {44, 160, 44},   {40, 39, 214},
                               {189, 103, 148}, {75, 86, 140},  {194, 119, 227}, {127, 127, 127}};

// A "nice" tick step for a span (1, 2 or 5 times a power of ten, ~5 ticks).
double TickStep(double span) {
  const double raw = span / 5.0;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0}) {
    if (m * power >= raw) return m * power;
  }
  return 10.0 * power;
}

std::string TickLabel(double v, double step) {
  if (step >= 1.0) return absl::StrFormat("%.0f", v);
  const int digits = std::min(6, static_cast<int>(std::ceil(-std::log10(step))));
  return absl::StrFormat("%.*f", digits, v);
}

void AutoRange(double& lo, double& hi, const std::vector<double>& values) {
  if (lo < hi) return;
  lo = 0.0;
  hi = 0.0;
  for (double v : values) hi = std::max(hi, v);
  if (hi <= lo) hi = lo + 1.0;
  hi *= 1.05;
}

}  // namespace

absl::StatusOr<cv::Mat> DrawLinePlot(const LinePlot& plot) {
  if (plot.width < 200 || plot.width > 4000 || plot.height < 200 || plot.height > 4000) {
    return absl::InvalidArgumentError("plot size: expected 200..4000 px");
  }
  std::vector<double> xs, ys;
  for (const PlotSeries& s : plot.series) {
    if (s.x.size() != s.y.size()) {
      return absl::InvalidArgumentError(absl::StrCat("series '", s.name, "': ", s.x.size(),
                                                     " x values but ", s.y.size(), " y values"));
    }
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        return absl::InvalidArgumentError(
            absl::StrCat("series '", s.name, "': point ", i, " is not finite"));
      }
      xs.push_back(s.x[i]);
      ys.push_back(s.y[i]);
    }
  }
  double x0 = plot.x_min, x1 = plot.x_max, y0 = plot.y_min, y1 = plot.y_max;
  AutoRange(x0, x1, xs);
  AutoRange(y0, y1, ys);
  cv::Mat image(plot.height, plot.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 80, right = 20, top = 40, bottom = 60;
  const cv::Rect area(left, top, plot.width - left - right, plot.height - top - bottom);
  auto px = [&](double x, double y) {
    return cv::Point(
        static_cast<int>(std::lround(area.x + (x - x0) / (x1 - x0) * area.width)),
        static_cast<int>(std::lround(area.y + area.height - (y - y0) / (y1 - y0) * area.height)));
  };
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  const cv::Scalar black(0, 0, 0), grid(225, 225, 225);
  for (int axis = 0; axis < 2; ++axis) {
    const double lo = axis == 0 ? x0 : y0, hi = axis == 0 ? x1 : y1;
    const double step = TickStep(hi - lo);
    for (double t = std::ceil(lo / step) * step; t <= hi + step * 1e-9; t += step) {
      const cv::Point a = axis == 0 ? px(t, y0) : px(x0, t);
      const cv::Point b = axis == 0 ? px(t, y1) : px(x1, t);
      cv::line(image, a, b, grid, 1);
      const std::string label = TickLabel(t, step);
      const cv::Point at = axis == 0 ? a + cv::Point(-12, 18) : a + cv::Point(-44, 5);
      cv::putText(image, label, at, font, 0.4, black, 1, cv::LINE_AA);
    }
  }
  cv::rectangle(image, area, black, 1);
  if (plot.diagonal) {
    cv::line(image, px(std::max(x0, y0), std::max(x0, y0)), px(std::min(x1, y1), std::min(x1, y1)),
             cv::Scalar(160, 160, 160), 1, cv::LINE_AA);
  }
  cv::putText(image, plot.title, {left, 25}, font, 0.6, black, 1, cv::LINE_AA);
  cv::putText(image, plot.x_label, {area.x + area.width / 2 - 60, plot.height - 15}, font, 0.5,
              black, 1, cv::LINE_AA);
  cv::Mat ylabel(30, area.height, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(ylabel, plot.y_label, {std::max(0, area.height / 2 - 80), 20}, font, 0.5, black, 1,
              cv::LINE_AA);
  cv::Mat rotated;
  cv::rotate(ylabel, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  rotated.copyTo(image(cv::Rect(2, area.y, rotated.cols, rotated.rows)));
  for (std::size_t k = 0; k < plot.series.size(); ++k) {
    const PlotSeries& s = plot.series[k];
    const cv::Scalar colour = kColours[k % std::size(kColours)];
    std::vector<cv::Point> points;
    for (std::size_t i = 0; i < s.x.size(); ++i) points.push_back(px(s.x[i], s.y[i]));
    cv::Mat clip = image(area);
    std::vector<cv::Point> shifted;
    for (const cv::Point& p : points) shifted.push_back(p - area.tl());
    if (shifted.size() > 1) cv::polylines(clip, shifted, false, colour, 2, cv::LINE_AA);
    if (s.markers) {
      for (const cv::Point& p : shifted) cv::circle(clip, p, 4, colour, cv::FILLED, cv::LINE_AA);
    }
    const int row = plot.legend_bottom ? area.height - 20 * static_cast<int>(plot.series.size() - k)
                                       : 20 + 20 * static_cast<int>(k);
    const cv::Point legend(area.x + area.width - 230, area.y + row);
    cv::line(image, legend, legend + cv::Point(25, 0), colour, 3, cv::LINE_AA);
    cv::putText(image, s.name, legend + cv::Point(32, 5), font, 0.45, black, 1, cv::LINE_AA);
  }
  return image;
}

}  // namespace dog::dogctl
