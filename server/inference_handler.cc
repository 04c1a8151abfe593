#include "server/inference_handler.h"

#include <algorithm>
#include <chrono>
#include <memory>
#include <utility>

#include "absl/strings/str_cat.h"
#include "core/grid/grid.h"
#include "server/status_map.h"
#include "wire/grid_codec.h"
#include "wire/response_codec.h"

namespace dog::server {

absl::string_view TaskName(v1::Task task) {
  switch (task) {
    case v1::TASK_SEGMENT:
      return "Segment";
    case v1::TASK_ORIENT:
      return "Orient";
    case v1::TASK_BASELINE:
      return "Baseline";
    default:
      return "UNSPECIFIED";
  }
}

FrameOutcome InferenceHandler::Handle(v1::Task task, absl::string_view rpc,
                                      const v1::InferenceRequest& request, SteadyTime received,
                                      SteadyTime started, v1::InferenceResponse* response) const {
  FrameOutcome outcome = Compute(task, request, received, started, response);
  const grpc::StatusCode code = ToGrpcCode(outcome.status.code());
  metrics_.CountRequest(outcome.model, rpc, code);
  metrics_.CountRejected(outcome.reason);
  if (outcome.status.ok()) metrics_.ObserveTiming(outcome.model, rpc, response->timing());
  return outcome;
}

void InferenceHandler::CountUnhandled(absl::string_view rpc, const absl::Status& status,
                                      RejectReason reason) const {
  metrics_.CountRequest("unknown", rpc, ToGrpcCode(status.code()));
  metrics_.CountRejected(reason);
}

std::string InferenceHandler::DefaultModelLabel(v1::Task task) const {
  absl::StatusOr<std::shared_ptr<const Servable>> s = registry_.Resolve(task, "", "");
  return s.ok() ? (*s)->info().name() : "unknown";
}

FrameOutcome InferenceHandler::Compute(v1::Task task, const v1::InferenceRequest& request,
                                       SteadyTime received, SteadyTime started,
                                       v1::InferenceResponse* response) const {
  FrameOutcome outcome;
  if (task != v1::TASK_SEGMENT && task != v1::TASK_ORIENT && task != v1::TASK_BASELINE) {
    outcome.status = absl::InvalidArgumentError(absl::StrCat(
        "task: expected TASK_SEGMENT, TASK_ORIENT or TASK_BASELINE, got ", static_cast<int>(task)));
    outcome.reason = RejectReason::kInvalidParameters;
    return outcome;
  }
  StageClock clock(started);
  absl::StatusOr<std::shared_ptr<const Servable>> servable =
      registry_.Resolve(task, request.model_name(), request.model_version());
  if (!servable.ok()) {
    outcome.status = servable.status();
    outcome.reason = absl::IsUnavailable(outcome.status) ? RejectReason::kModelUnavailable
                     : absl::IsNotFound(outcome.status)  ? RejectReason::kUnknownModel
                                                         : RejectReason::kInvalidParameters;
    return outcome;
  }
  outcome.model = (*servable)->info().name();
  if (absl::Status s = (*servable)->CheckRequest(task, request); !s.ok()) {
    outcome.status = s;
    outcome.reason = RejectReason::kInvalidParameters;
    return outcome;
  }
  if (!request.has_grid()) {
    outcome.status = absl::InvalidArgumentError("grid: required field is missing");
    outcome.reason = RejectReason::kInvalidGrid;
    return outcome;
  }
  absl::StatusOr<Grid> grid = wire::GridFromProto(request.grid());
  if (!grid.ok()) {
    outcome.status = grid.status();
    outcome.reason = RejectReason::kInvalidGrid;
    return outcome;
  }
  const double decode_us = clock.LapUs();

  ServableTiming stages;
  absl::StatusOr<FrameResult> result = (*servable)->Run(task, request, *grid, &stages);
  if (!result.ok()) {
    outcome.status = result.status();
    outcome.reason = absl::IsInvalidArgument(outcome.status) ? RejectReason::kInvalidParameters
                                                             : RejectReason::kInternal;
    return outcome;
  }
  clock.LapUs();  // the servable timed its own stages

  const v1::ModelInfo& info = (*servable)->info();
  response->Clear();
  response->set_task(task);
  response->set_model_name(info.name());
  response->set_model_version(info.version());
  response->set_frame_index(grid->frame_index);
  response->set_timestamp_us(grid->timestamp_us);
  response->set_rows(static_cast<uint32_t>(grid->rows()));
  response->set_cols(static_cast<uint32_t>(grid->cols()));
  response->set_labels(wire::LabelsToBytes(result->labels));
  if (!result->dynamic_probability.empty() && !request.omit_probability()) {
    wire::SetProbabilityPlane(result->dynamic_probability, request.probability_dtype(),
                              response->mutable_dynamic_probability());
  }
  if (!result->orientation.empty() && request.include_orientation_plane()) {
    wire::SetPlane(result->orientation, PlaneDtype::kFloat32, response->mutable_orientation());
  }
  for (const DynamicObject& object : result->objects) {
    wire::ObjectToProto(object, response->add_objects());
  }
  response->set_occupancy_threshold(result->occupancy_threshold);
  response->set_mahalanobis_threshold(result->mahalanobis_threshold);
  response->set_decision_threshold(result->decision_threshold);
  const double encode_us = clock.LapUs();

  v1::StageTiming* timing = response->mutable_timing();
  timing->set_decode_us(decode_us);
  timing->set_queue_us(MicrosBetween(received, started));
  timing->set_preprocess_us(stages.preprocess_us);
  timing->set_infer_us(stages.infer_us);
  timing->set_postprocess_us(stages.postprocess_us);
  timing->set_encode_us(encode_us);
  timing->set_total_us(MicrosBetween(received, std::chrono::steady_clock::now()));

  const auto dynamic = static_cast<std::size_t>(std::count(
      result->labels.begin(), result->labels.end(), static_cast<uint8_t>(CellLabel::kDynamic)));
  const auto is_static = static_cast<std::size_t>(std::count(
      result->labels.begin(), result->labels.end(), static_cast<uint8_t>(CellLabel::kStatic)));
  metrics_.ObserveFrame(outcome.model, result->objects.size(), dynamic, dynamic + is_static);
  outcome.status = absl::OkStatus();
  return outcome;
}

}  // namespace dog::server
