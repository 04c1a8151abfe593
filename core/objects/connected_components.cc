#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <span>
#include <vector>

#include "core/objects/clustering.h"

namespace dog::objects_internal {

std::vector<uint32_t> ConnectedComponentClusters(const GridGeometry& geometry,
                                                 std::span<const uint8_t> labels,
                                                 const FastPath& path) {
  const std::size_t n = labels.size();
  std::vector<uint32_t> ids(n, 0);
  if (n == 0) return ids;
  cv::Mat mask(geometry.rows, geometry.cols, CV_8U);
  uint8_t* const m = mask.ptr<uint8_t>();
  constexpr auto kDynamic = static_cast<uint8_t>(CellLabel::kDynamic);
  for (std::size_t i = 0; i < n; ++i) m[i] = labels[i] == kDynamic ? 1 : 0;

  // OpenCV writes the component labels straight into `ids` (same size and 32-bit type).
  cv::Mat components(geometry.rows, geometry.cols, CV_32S, ids.data());
  cv::Mat stats;
  cv::Mat centroids;
  const int count = cv::connectedComponentsWithStats(mask, components, stats, centroids,
                                                     path.connectivity, CV_32S);
  std::vector<uint8_t> drop(static_cast<std::size_t>(count), 0);
  for (int k = 1; k < count; ++k) {
    drop[k] = stats.at<int>(k, cv::CC_STAT_AREA) < path.min_component ? 1 : 0;
  }
  RelabelByFirstCell(ids, static_cast<uint32_t>(count - 1), drop);
  return ids;
}

}  // namespace dog::objects_internal
