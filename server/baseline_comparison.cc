#include "server/baseline_comparison.h"

#include <utility>

#include "absl/strings/str_cat.h"

namespace dog::server {
namespace {

constexpr auto kFree = static_cast<uint8_t>(CellLabel::kFreeOrUnknown);
constexpr auto kDynamic = static_cast<uint8_t>(CellLabel::kDynamic);

// Per cell: 1 when the cell belongs to one of `objects`.
std::vector<uint8_t> ObjectMask(std::size_t cells, const std::vector<DynamicObject>& objects) {
  std::vector<uint8_t> mask(cells, 0);
  for (const DynamicObject& o : objects) {
    for (int c : o.cells) {
      if (c >= 0 && static_cast<std::size_t>(c) < cells) mask[c] = 1;
    }
  }
  return mask;
}

bool Overlaps(const DynamicObject& object, const std::vector<uint8_t>& mask) {
  for (int c : object.cells) {
    if (c >= 0 && static_cast<std::size_t>(c) < mask.size() && mask[c] != 0) return true;
  }
  return false;
}

}  // namespace

BaselineAgreement CompareLabels(std::span<const uint8_t> cnn_labels,
                                const std::vector<DynamicObject>& cnn_objects,
                                std::span<const uint8_t> baseline_labels,
                                const std::vector<DynamicObject>& baseline_objects) {
  BaselineAgreement out;
  std::size_t occupied = 0, differ = 0, tp = 0, fp = 0, fn = 0;
  const std::size_t n = std::min(cnn_labels.size(), baseline_labels.size());
  for (std::size_t i = 0; i < n; ++i) {
    const uint8_t a = cnn_labels[i], b = baseline_labels[i];
    if (a == kFree && b == kFree) continue;
    ++occupied;
    if (a != b) ++differ;
    const bool cnn_dynamic = a == kDynamic, base_dynamic = b == kDynamic;
    tp += cnn_dynamic && base_dynamic;
    fp += cnn_dynamic && !base_dynamic;
    fn += !cnn_dynamic && base_dynamic;
  }
  out.dynamic_f1 = tp + fp + fn == 0
                       ? 1.0
                       : 2.0 * static_cast<double>(tp) / static_cast<double>(2 * tp + fp + fn);
  out.disagreement_ratio =
      occupied == 0 ? 0.0 : static_cast<double>(differ) / static_cast<double>(occupied);
  const std::vector<uint8_t> base_mask = ObjectMask(n, baseline_objects);
  const std::vector<uint8_t> cnn_mask = ObjectMask(n, cnn_objects);
  for (const DynamicObject& o : cnn_objects) {
    if (!Overlaps(o, base_mask)) out.objects_only_cnn.push_back(o.id);
  }
  for (const DynamicObject& o : baseline_objects) {
    if (!Overlaps(o, cnn_mask)) ++out.objects_only_baseline;
  }
  out.baseline_labels.assign(baseline_labels.begin(), baseline_labels.end());
  return out;
}

absl::StatusOr<BaselineAgreement> CompareWithBaseline(const Grid& grid,
                                                      std::span<const uint8_t> cnn_labels,
                                                      const std::vector<DynamicObject>& cnn_objects,
                                                      const BaselineParams& baseline,
                                                      const ClusterParams& clustering) {
  if (cnn_labels.size() != grid.cell_count()) {
    return absl::InvalidArgumentError(absl::StrCat("compare_with_baseline: ", cnn_labels.size(),
                                                   " labels for ", grid.cell_count(), " cells"));
  }
  std::vector<uint8_t> labels(grid.cell_count());
  if (absl::Status s = ClassifyBaseline(grid, baseline, labels); !s.ok()) return s;
  absl::StatusOr<std::vector<uint32_t>> ids =
      ClusterDynamicCells(grid.geometry(), labels, clustering);
  if (!ids.ok()) return ids.status();
  const std::vector<DynamicObject> objects = ExtractObjects(grid, *ids);
  return CompareLabels(cnn_labels, cnn_objects, labels, objects);
}

}  // namespace dog::server
