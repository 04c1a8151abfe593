#include "server/inference_handler.h"

#include <algorithm>
#include <chrono>
#include <future>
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
  std::promise<FrameOutcome> promise;
  std::future<FrameOutcome> future = promise.get_future();
  Start(task, rpc, request, received, started, CallInfo{}, response,
        [&promise](FrameOutcome outcome) mutable { promise.set_value(std::move(outcome)); });
  return future.get();
}

void InferenceHandler::CountUnhandled(absl::string_view rpc, const absl::Status& status,
                                      RejectReason reason, absl::string_view model) const {
  metrics_.CountRequest(model, rpc, ToGrpcCode(status.code()));
  metrics_.CountRejected(reason);
}

std::string InferenceHandler::ModelLabel(v1::Task task, const v1::InferenceRequest& request) const {
  absl::StatusOr<std::shared_ptr<const Servable>> s =
      registry_.Resolve(task, request.model_name(), request.model_version());
  return s.ok() ? (*s)->info().name() : "unknown";
}

std::string InferenceHandler::DefaultModelLabel(v1::Task task) const {
  absl::StatusOr<std::shared_ptr<const Servable>> s = registry_.Resolve(task, "", "");
  return s.ok() ? (*s)->info().name() : "unknown";
}

void InferenceHandler::Answer(FrameOutcome outcome, absl::string_view rpc,
                              v1::InferenceResponse* response, OutcomeCallback done) const {
  metrics_.CountRequest(outcome.model, rpc, ToGrpcCode(outcome.status.code()));
  metrics_.CountRejected(outcome.reason);
  if (outcome.status.ok()) metrics_.ObserveTiming(outcome.model, rpc, response->timing());
  std::move(done)(std::move(outcome));
}

void InferenceHandler::Start(v1::Task task, absl::string_view rpc,
                             const v1::InferenceRequest& request, SteadyTime received,
                             SteadyTime started, CallInfo call, v1::InferenceResponse* response,
                             OutcomeCallback done) const {
  FrameOutcome outcome;
  auto fail = [&](absl::Status status, RejectReason reason) {
    outcome.status = std::move(status);
    outcome.reason = reason;
    Answer(std::move(outcome), rpc, response, std::move(done));
  };
  if (task != v1::TASK_SEGMENT && task != v1::TASK_ORIENT && task != v1::TASK_BASELINE) {
    return fail(absl::InvalidArgumentError(
                    absl::StrCat("task: expected TASK_SEGMENT, TASK_ORIENT or TASK_BASELINE, got ",
                                 static_cast<int>(task))),
                RejectReason::kInvalidParameters);
  }
  StageClock clock(started);
  absl::StatusOr<std::shared_ptr<const Servable>> servable =
      registry_.Resolve(task, request.model_name(), request.model_version());
  if (!servable.ok()) {
    const RejectReason reason =
        absl::IsUnavailable(servable.status()) ? RejectReason::kModelUnavailable
        : absl::IsNotFound(servable.status())  ? RejectReason::kUnknownModel
                                               : RejectReason::kInvalidParameters;
    return fail(servable.status(), reason);
  }
  outcome.model = (*servable)->info().name();
  if (absl::Status s = (*servable)->CheckRequest(task, request); !s.ok()) {
    return fail(s, RejectReason::kInvalidParameters);
  }
  // An unknown response dtype is refused like an unknown plane dtype (it used to fall back to
  // UINT8 silently, so a client asking for a dtype this server does not know never learnt so).
  if (!v1::PlaneDtype_IsValid(request.probability_dtype())) {
    return fail(absl::InvalidArgumentError(absl::StrCat(
                    "probability_dtype: expected UNSPECIFIED (0), FLOAT32 (1), FLOAT16 (2) or "
                    "UINT8 (3), got ",
                    static_cast<int>(request.probability_dtype()))),
                RejectReason::kInvalidParameters);
  }
  // From here until Submit, the model's batcher knows this frame is coming (a lone frame of an
  // idle model does not wait for company; one that has company coming does).
  ExpectedFrame expected = (*servable)->ExpectFrame();
  if (!request.has_grid()) {
    return fail(absl::InvalidArgumentError("grid: required field is missing"),
                RejectReason::kInvalidGrid);
  }
  const auto resolve = [this](const v1::SharedMemoryRef& ref, uint64_t length,
                              std::string_view field) {
    return ResolveSharedPlane(shared_memory_, ref, length, field);
  };
  const wire::SharedMemoryResolver resolver(resolve);
  absl::StatusOr<Grid> grid = wire::GridFromProto(
      request.grid(), ValidationOptions{},
      (*servable)->keeps_wire_planes() ? wire::KeepWirePlanes::kYes : wire::KeepWirePlanes::kNo,
      &resolver);
  if (!grid.ok()) return fail(grid.status(), RejectReason::kInvalidGrid);
  // Checked on the validated grid size, before any model work.
  absl::StatusOr<SharedMemoryOutput> output =
      PrepareSharedMemoryOutput(shared_memory_, task, request);
  if (!output.ok()) return fail(output.status(), RejectReason::kInvalidParameters);
  const double decode_us = clock.LapUs();

  FrameWork work;
  work.task = task;
  work.request = &request;
  work.grid = std::make_shared<const Grid>(*std::move(grid));
  work.deadline = call.deadline;
  work.is_cancelled = std::move(call.is_cancelled);
  work.is_superseded = std::move(call.is_superseded);
  work.expected = std::move(expected);
  std::shared_ptr<const Servable> held = *servable;
  const Servable& target = *held;
  // `held` keeps the servable alive until the frame is answered, even when it is unloaded.
  target.Submit(std::move(work),
                [this, task, rpc, &request, received, started, decode_us, held = std::move(held),
                 output = *std::move(output), response, done = std::move(done)](
                    absl::StatusOr<FrameResult> result, ServableTiming stages) mutable {
                  Finish(task, rpc, request, received, started, decode_us, std::move(held),
                         std::move(result), stages, output, response, std::move(done));
                });
}

void InferenceHandler::Finish(v1::Task task, absl::string_view rpc,
                              const v1::InferenceRequest& request, SteadyTime received,
                              SteadyTime started, double decode_us,
                              std::shared_ptr<const Servable> servable,
                              absl::StatusOr<FrameResult> result, const ServableTiming& stages,
                              const SharedMemoryOutput& output, v1::InferenceResponse* response,
                              OutcomeCallback done) const {
  const v1::ModelInfo& info = servable->info();
  FrameOutcome outcome;
  outcome.model = info.name();
  if (!result.ok()) {
    outcome.status = result.status();
    switch (result.status().code()) {
      case absl::StatusCode::kInvalidArgument:
        outcome.reason = RejectReason::kInvalidParameters;
        break;
      case absl::StatusCode::kUnavailable:
        outcome.reason = RejectReason::kQueueFull;
        break;
      case absl::StatusCode::kDeadlineExceeded:
        outcome.reason = RejectReason::kDeadlineExceeded;
        break;
      case absl::StatusCode::kCancelled:
        outcome.reason = RejectReason::kCancelled;
        break;
      case absl::StatusCode::kAborted:
        outcome.reason = RejectReason::kSuperseded;
        metrics_.CountStale(info.name());
        break;
      default:
        outcome.reason = RejectReason::kInternal;
    }
    return Answer(std::move(outcome), rpc, response, std::move(done));
  }
  StageClock clock;
  response->Clear();
  response->set_task(task);
  response->set_model_name(info.name());
  response->set_model_version(info.version());
  response->set_frame_index(request.grid().frame_index());
  response->set_timestamp_us(request.grid().timestamp_us());
  response->set_rows(request.grid().rows());
  response->set_cols(request.grid().cols());
  const wire::ProbabilityPlanes probability =
      request.omit_probability()
          ? wire::ProbabilityPlanes{}
          : wire::ProbabilityPlanes{result->dynamic_probability, result->dynamic_probability_uint8};
  const std::span<const float> orientation = request.include_orientation_plane()
                                                 ? std::span<const float>(result->orientation)
                                                 : std::span<const float>();
  if (output.region != nullptr) {
    output.Write(LabelBytes(result->labels), probability, orientation, response);
  } else {
    response->set_labels(wire::LabelsToBytes(LabelBytes(result->labels)));
    if (!probability.empty()) {
      wire::SetProbabilityPlane(probability, request.probability_dtype(),
                                response->mutable_dynamic_probability());
    }
    if (!orientation.empty()) {
      wire::SetPlane(orientation, PlaneDtype::kFloat32, response->mutable_orientation());
    }
  }
  for (const DynamicObject& object : result->objects) {
    wire::ObjectToProto(object, response->add_objects());
  }
  response->set_occupancy_threshold(result->occupancy_threshold);
  response->set_mahalanobis_threshold(result->mahalanobis_threshold);
  response->set_decision_threshold(result->decision_threshold);
  if (result->comparison) {
    const BaselineAgreement& a = *result->comparison;
    v1::BaselineAgreement* c = response->mutable_comparison();
    c->set_dynamic_f1(a.dynamic_f1);
    c->set_disagreement_ratio(a.disagreement_ratio);
    for (uint32_t id : a.objects_only_cnn) c->add_objects_only_cnn(id);
    c->set_objects_only_baseline(a.objects_only_baseline);
    c->set_baseline_labels(wire::LabelsToBytes(a.baseline_labels));
    metrics_.ObserveComparison(info.name(), a.disagreement_ratio);
  }
  const double encode_us = clock.LapUs();

  v1::StageTiming* timing = response->mutable_timing();
  timing->set_decode_us(decode_us);
  timing->set_queue_us(MicrosBetween(received, started) + stages.queue_us);
  timing->set_preprocess_us(stages.preprocess_us);
  timing->set_infer_us(stages.infer_us);
  timing->set_postprocess_us(stages.postprocess_us);
  timing->set_encode_us(encode_us);
  timing->set_batch_size(static_cast<uint32_t>(stages.batch_size));
  timing->set_total_us(MicrosBetween(received, std::chrono::steady_clock::now()));

  const LabelCounts counts = CountLabels(LabelBytes(result->labels));
  metrics_.ObserveFrame(outcome.model, result->objects.size(), counts.dynamic,
                        counts.dynamic + counts.is_static);
  outcome.status = absl::OkStatus();
  Answer(std::move(outcome), rpc, response, std::move(done));
}

}  // namespace dog::server
