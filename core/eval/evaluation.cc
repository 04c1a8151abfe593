#include "core/eval/evaluation.h"

#include <cmath>
#include <set>

#include "absl/strings/str_cat.h"
#include "core/grid/derived.h"

namespace dog::eval {
namespace {

absl::Status CheckSize(std::size_t got, std::size_t want, std::string_view what) {
  if (got == want) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat(std::string(what), ": expected ", want, " cells (rows x cols), got ", got));
}

// Over the objects whose DOG speed (or, with `by_truth_speed`, true speed) is above min_speed.
HeadingErrorStats Errors(const std::vector<ObjectHeading>& objects, double min_speed, bool cnn,
                         bool by_truth_speed) {
  std::vector<double> predicted, truth;
  for (const ObjectHeading& o : objects) {
    if (!((by_truth_speed ? o.truth_speed_mps : o.speed_mps) > min_speed)) continue;
    if (cnn && !o.cnn_rad.has_value()) continue;
    predicted.push_back(cnn ? *o.cnn_rad : o.velocity_rad);
    truth.push_back(o.truth_rad);
  }
  return HeadingErrors(predicted, truth);
}

}  // namespace

absl::Status Evaluation::Add(std::string_view group, std::string_view method, const Grid& grid,
                             const FrameTruth& truth, const MethodOutput& output) {
  if (!(settings_.occupancy_threshold >= 0.0f && settings_.occupancy_threshold <= 1.0f)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "occupancy_threshold: expected a value in [0, 1], got ", settings_.occupancy_threshold));
  }
  const std::size_t n = grid.cell_count();
  for (absl::Status s : {CheckSize(truth.labels.size(), n, "truth.labels"),
                         CheckSize(truth.heading.size(), n, "truth.heading"),
                         CheckSize(output.scores.size(), n, "scores"),
                         CheckSize(output.labels.size(), n, "labels")}) {
    if (!s.ok()) return s;
  }
  if (!output.cnn_heading.empty()) {
    if (absl::Status s = CheckSize(output.cnn_heading.size(), n, "cnn_heading"); !s.ok()) return s;
  }
  Accumulator& acc = acc_[{std::string(group), std::string(method)}];
  const auto occ = grid.plane(Channel::kOccMass), free = grid.plane(Channel::kFreeMass);
  std::vector<uint8_t> predicted(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isnan(output.scores[i])) {
      return absl::InvalidArgumentError(absl::StrCat("scores: cell ", i, " is nan"));
    }
    if (PignisticOccupancy(occ[i], free[i]) < settings_.occupancy_threshold) continue;
    const bool is_dynamic = truth.labels[i] == static_cast<uint8_t>(CellLabel::kDynamic);
    const bool says_dynamic = output.labels[i] == static_cast<uint8_t>(CellLabel::kDynamic);
    predicted[i] = says_dynamic ? 1 : 0;
    acc.confusion.Add(says_dynamic, is_dynamic);
    acc.scores.push_back(output.scores[i]);
    acc.truth.push_back(is_dynamic ? 1 : 0);
  }
  auto objects = ObjectHeadings(grid, truth.labels, truth.heading, predicted, output.cnn_heading,
                                truth.objects);
  if (!objects.ok()) return objects.status();
  acc.objects.insert(acc.objects.end(), objects->begin(), objects->end());
  ++acc.frames;
  return absl::OkStatus();
}

std::vector<std::string> Evaluation::groups() const {
  std::set<std::string> names;
  for (const auto& [key, acc] : acc_) names.insert(key.first);
  return {names.begin(), names.end()};
}

std::vector<std::string> Evaluation::methods() const {
  std::set<std::string> names;
  for (const auto& [key, acc] : acc_) names.insert(key.second);
  return {names.begin(), names.end()};
}

MethodSummary Evaluation::Summarize(std::string_view group, std::string_view method) const {
  MethodSummary summary;
  Confusion confusion;
  std::vector<float> scores;
  std::vector<uint8_t> truth;
  std::vector<ObjectHeading> objects;
  for (const auto& [key, acc] : acc_) {
    if (key.second != method || (!group.empty() && key.first != group)) continue;
    summary.frames += acc.frames;
    confusion.Merge(acc.confusion);
    scores.insert(scores.end(), acc.scores.begin(), acc.scores.end());
    truth.insert(truth.end(), acc.truth.begin(), acc.truth.end());
    objects.insert(objects.end(), acc.objects.begin(), acc.objects.end());
  }
  summary.occupied_cells = static_cast<int64_t>(truth.size());
  for (uint8_t t : truth) summary.dynamic_cells += t;
  summary.at_threshold = MetricsOf(confusion);
  summary.roc = ComputeRoc(scores, truth);
  summary.auc = Auc(summary.roc);
  summary.heading_velocity = Errors(objects, 0.0, false, false);
  summary.heading_cnn = Errors(objects, 0.0, true, false);
  summary.heading_velocity_fast = Errors(objects, settings_.fast_speed_mps, false, true);
  summary.heading_cnn_fast = Errors(objects, settings_.fast_speed_mps, true, true);
  return summary;
}

}  // namespace dog::eval
