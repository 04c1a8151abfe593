// Line charts as PNG (OpenCV drawing), for dogctl eval's ROC curves and dogctl bench's latency
// percentiles against throughput: axes with ticks and labels, one polyline (and markers) per
// series, a legend. Deterministic for the same input.
#ifndef DOG_CLIENT_DOGCTL_LINE_PLOT_H_
#define DOG_CLIENT_DOGCTL_LINE_PLOT_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "opencv2/core.hpp"

namespace dog::dogctl {

struct PlotSeries {
  std::string name;
  std::vector<double> x;
  std::vector<double> y;
  bool markers = false;
};

struct LinePlot {
  std::string title;
  std::string x_label;
  std::string y_label;
  // Axis ranges; when min >= max the range is taken from the data (with 5 % margin, from 0).
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;
  bool diagonal = false;       // draw the y = x reference line (ROC chance level)
  bool legend_bottom = false;  // legend in the lower right corner instead of the upper right
  std::vector<PlotSeries> series;
  int width = 800;
  int height = 600;
};

// INVALID_ARGUMENT when a series' x and y differ in length or hold non-finite values, or the
// size is outside 200..4000 px.
absl::StatusOr<cv::Mat> DrawLinePlot(const LinePlot& plot);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_LINE_PLOT_H_
