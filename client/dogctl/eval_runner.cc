#include "client/dogctl/eval_runner.h"

#include <algorithm>
#include <utility>

#include "absl/strings/str_cat.h"
#include "client/dogctl/frame_source.h"
#include "client/dogctl/truth_planes.h"
#include "core/grid/derived.h"
#include "wire/grid_codec.h"
#include "wire/response_codec.h"

namespace dog::dogctl {
namespace {

absl::Status Framed(const absl::Status& s, const std::string& where) {
  return absl::Status(s.code(), absl::StrCat(where, std::string(s.message())));
}

absl::StatusOr<std::vector<float>> DecodeCellPlane(const v1::Plane& plane, const Grid& grid,
                                                   const char* field) {
  std::vector<float> out(grid.cell_count());
  if (absl::Status s = DecodePlane(wire::ViewOf(plane), field, grid.rows(), grid.cols(), out);
      !s.ok()) {
    return s;
  }
  return out;
}

// One method on one frame.
absl::Status EvaluateMethod(const client::DogClient& client, EvalMethod& method,
                            const EvalRunSettings& settings, const v1::DogGrid& msg,
                            const Grid& grid, const eval::FrameTruth& truth,
                            const std::string& group, eval::Evaluation& evaluation) {
  v1::InferenceRequest request;
  *request.mutable_grid() = msg;
  request.mutable_baseline()->set_occupancy_threshold(settings.occupancy_threshold);
  v1::Task task = v1::TASK_BASELINE;
  if (method.baseline) {
    request.set_omit_probability(true);
    if (settings.mahalanobis_threshold) {
      request.mutable_baseline()->set_mahalanobis_threshold(*settings.mahalanobis_threshold);
    }
  } else {
    task = method.orientation ? v1::TASK_ORIENT : v1::TASK_SEGMENT;
    request.set_model_name(method.name);
    request.set_probability_dtype(v1::PLANE_DTYPE_FLOAT32);
    request.set_include_orientation_plane(method.orientation);
    if (settings.decision_threshold) request.set_decision_threshold(*settings.decision_threshold);
  }
  auto response = client.Run(task, request);
  if (!response.ok()) return response.status();
  method.version = response->model_version();
  method.threshold =
      method.baseline ? response->mahalanobis_threshold() : response->decision_threshold();
  auto labels = wire::LabelsFromResponse(*response);
  if (!labels.ok()) return labels.status();
  std::vector<float> scores(grid.cell_count());
  std::vector<float> heading;
  if (method.baseline) {
    ComputeMahalanobisDistance(grid, scores);
  } else {
    auto probability =
        DecodeCellPlane(response->dynamic_probability(), grid, "response.dynamic_probability");
    if (!probability.ok()) return probability.status();
    scores = *std::move(probability);
    if (method.orientation) {
      auto orientation = DecodeCellPlane(response->orientation(), grid, "response.orientation");
      if (!orientation.ok()) return orientation.status();
      heading = *std::move(orientation);
    }
  }
  return evaluation.Add(group, method.name, grid, truth, {scores, *labels, heading});
}

}  // namespace

absl::StatusOr<std::vector<EvalMethod>> ResolveMethods(const client::DogClient& client,
                                                       const std::vector<std::string>& names) {
  std::vector<EvalMethod> methods;
  for (const std::string& name : names) {
    EvalMethod m;
    if (name == "baseline" || name == kBaselineMethod) {
      m.name = kBaselineMethod;
      m.baseline = true;
    } else {
      auto info = client.GetModelInfo(name);
      if (!info.ok()) {
        return absl::Status(info.status().code(),
                            absl::StrCat("--models: ", name, ": ", info.status().message()));
      }
      if (std::find(info->tasks().begin(), info->tasks().end(), v1::TASK_SEGMENT) ==
          info->tasks().end()) {
        return absl::InvalidArgumentError(
            absl::StrCat("--models: model '", name, "' does not serve segmentation"));
      }
      m.name = name;
      m.orientation = info->orientation_heads();
    }
    for (const EvalMethod& other : methods) {
      if (other.name == m.name) {
        return absl::InvalidArgumentError(absl::StrCat("--models: '", name, "' given twice"));
      }
    }
    methods.push_back(std::move(m));
  }
  return methods;
}

absl::Status RunEvaluation(const client::DogClient& client, EvalRunSettings& settings,
                           eval::Evaluation& evaluation, ProgressReporter& progress) {
  uint64_t done = 0;
  for (const std::string& path : settings.recordings) {
    auto source = FrameSource::Open(path);
    if (!source.ok()) return source.status();
    std::string group = source->header().has_value() ? source->header()->scenario() : "";
    if (group.empty()) group = "unknown";
    while (true) {
      auto raw = source->Next();
      if (!raw.ok()) return raw.status();
      if (!raw->has_value()) break;
      progress.Update(++done);
      if ((*raw)->frame_index % settings.every != 0) continue;
      const std::string where = absl::StrCat(path, ": frame ", (*raw)->frame_index, ": ");
      auto frame = ParseFrame(**raw);
      if (!frame.ok()) return frame.status();
      if (!frame->truth.has_value()) {
        return absl::FailedPreconditionError(where + "no ground-truth record to evaluate against");
      }
      auto grid = wire::GridFromProto(frame->grid);
      if (!grid.ok()) return Framed(grid.status(), where);
      auto truth = TruthFromProto(*frame->truth, grid->rows(), grid->cols());
      if (!truth.ok()) return Framed(truth.status(), where);
      const std::vector<eval::TruthObject> objects =
          TruthObjectsFromProto(*frame->truth, grid->geometry());
      const eval::FrameTruth frame_truth{truth->labels, truth->heading, objects};
      for (EvalMethod& method : settings.methods) {
        absl::Status s = EvaluateMethod(client, method, settings, frame->grid, *grid, frame_truth,
                                        group, evaluation);
        if (!s.ok()) return Framed(s, absl::StrCat(where, method.name, ": "));
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace dog::dogctl
