#include "server/cnn_servable.h"

#include <cmath>
#include <cstdint>
#include <future>
#include <utility>
#include <vector>

#include "absl/memory/memory.h"
#include "absl/strings/str_cat.h"
#include "core/grid/plane_codec.h"
#include "server/stage_clock.h"
#include "wire/params_codec.h"
#include "wire/response_codec.h"

namespace dog::server {

float CnnObjectScore(const DynamicObject& object, std::span<const float> probability) {
  if (object.cells.empty()) return 0.0f;
  double sum = 0.0;
  for (int c : object.cells) sum += probability[static_cast<std::size_t>(c)];
  return static_cast<float>(sum / static_cast<double>(object.cells.size()));
}

float CnnObjectScore(const DynamicObject& object, std::span<const uint8_t> probability_uint8) {
  if (object.cells.empty()) return 0.0f;
  uint64_t sum = 0;
  for (int c : object.cells) sum += probability_uint8[static_cast<std::size_t>(c)];
  return static_cast<float>(static_cast<double>(sum) * kUnitIntervalUint8.scale /
                            static_cast<double>(object.cells.size()));
}

namespace {

// Whether the answer to `request` carries its probability plane as floats (FLOAT32, FLOAT16);
// otherwise it is UINT8 or omitted, and the UINT8 plane is all the frame needs.
bool AnswersFloatProbability(const v1::InferenceRequest& request) {
  return !request.omit_probability() &&
         wire::ProbabilityEncodingFor(request.probability_dtype()).dtype != PlaneDtype::kUint8;
}

}  // namespace

std::optional<double> CnnObjectHeading(const DynamicObject& object,
                                       std::span<const float> orientation) {
  std::vector<float> sin_plane, cos_plane;
  std::vector<int> local;
  sin_plane.reserve(object.cells.size());
  cos_plane.reserve(object.cells.size());
  local.reserve(object.cells.size());
  for (int c : object.cells) {
    const float a = orientation[static_cast<std::size_t>(c)];
    local.push_back(static_cast<int>(local.size()));
    sin_plane.push_back(std::sin(a));
    cos_plane.push_back(std::cos(a));
  }
  return MeanHeading(local, sin_plane, cos_plane);
}

absl::StatusOr<std::unique_ptr<CnnServable>> CnnServable::Create(CnnServableParts parts) {
  if (parts.devices.empty()) return absl::InvalidArgumentError("CnnServable: no device");
  if (!parts.executor) return absl::InvalidArgumentError("CnnServable: no executor");
  for (const DeviceSessions& instance : parts.devices) {
    if (instance.model == nullptr) {
      return absl::InvalidArgumentError(
          absl::StrCat("CnnServable: no model on device ", instance.device));
    }
    if (instance.sessions.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("CnnServable: no session on device ", instance.device));
    }
    if (parts.batching.max_batch > instance.model->info().max_batch) {
      return absl::InvalidArgumentError(absl::StrCat(
          "CnnServable: max_batch ", parts.batching.max_batch, " exceeds the sessions' ",
          instance.model->info().max_batch, " on device ", instance.device));
    }
  }
  return absl::WrapUnique(new CnnServable(std::move(parts)));
}

CnnServable::CnnServable(CnnServableParts parts)
    : info_(std::move(parts.info)),
      model_(parts.devices.front().model),
      baseline_defaults_(parts.baseline_defaults),
      clustering_defaults_(parts.clustering_defaults),
      memory_bytes_(parts.memory_bytes),
      executor_(std::move(parts.executor)),
      observer_(std::move(parts.observer)),
      batcher_(
          std::make_unique<Batcher>(parts.batching, std::move(parts.devices), observer_.get())) {}

CnnServable::~CnnServable() { batcher_->Shutdown(); }

absl::Status CnnServable::CheckRequest(v1::Task task, const v1::InferenceRequest& request) const {
  if (task != v1::TASK_SEGMENT && !(task == v1::TASK_ORIENT && info_.orientation_heads())) {
    return absl::InvalidArgumentError(absl::StrCat(
        "model_name: model \"", info_.name(), "\" serves ",
        info_.orientation_heads() ? "Segment and Orient" : "only Segment (no orientation heads)"));
  }
  if (absl::StatusOr<BaselineParams> p =
          wire::BaselineParamsFromProto(request.baseline(), baseline_defaults_);
      !p.ok()) {
    return p.status();
  }
  if (absl::StatusOr<ClusterParams> c =
          wire::ClusterParamsFromProto(request.clustering(), clustering_defaults_);
      !c.ok()) {
    return c.status();
  }
  if (request.has_decision_threshold()) {
    const float t = request.decision_threshold();
    if (!std::isfinite(t) || t < 0.0f || t > 1.0f) {
      return absl::InvalidArgumentError(
          absl::StrCat("decision_threshold: expected a finite value in [0, 1], got ", t));
    }
  }
  if (request.has_grid() &&
      (request.grid().rows() != info_.rows() || request.grid().cols() != info_.cols())) {
    return absl::InvalidArgumentError(absl::StrCat(
        "grid.rows x grid.cols: model \"", info_.name(), "\" serves ", info_.rows(), " x ",
        info_.cols(), " grids, got ", request.grid().rows(), " x ", request.grid().cols()));
  }
  return absl::OkStatus();
}

engine::FrameOptions CnnServable::OptionsFor(v1::Task task,
                                             const v1::InferenceRequest& request) const {
  engine::FrameOptions options;
  // CheckRequest validated these.
  options.occupancy_threshold =
      wire::BaselineParamsFromProto(request.baseline(), baseline_defaults_)->occupancy_threshold;
  if (request.has_decision_threshold()) options.decision_threshold = request.decision_threshold();
  // Only Orient reads the angles: a batch of Segment frames leaves them on the device (the
  // batcher still batches both tasks together and decodes the angles when one frame wants them).
  options.want_orientation = task == v1::TASK_ORIENT && info_.orientation_heads();
  // The device quantises the UINT8 answer; the float plane comes back only for float answers.
  options.want_probability = AnswersFloatProbability(request);
  options.want_probability_uint8 = !options.want_probability;
  return options;
}

void CnnServable::Submit(FrameWork work, FrameDone done) const {
  Enqueue(std::move(work), std::move(done), /*post_inline=*/false);
}

absl::StatusOr<FrameResult> CnnServable::Run(v1::Task task, const v1::InferenceRequest& request,
                                             const Grid& grid, ServableTiming* timing) const {
  FrameWork work;
  work.task = task;
  work.request = &request;
  work.grid = std::make_shared<const Grid>(grid);
  std::promise<std::pair<absl::StatusOr<FrameResult>, ServableTiming>> promise;
  auto future = promise.get_future();
  Enqueue(
      std::move(work),
      [&promise](absl::StatusOr<FrameResult> result, ServableTiming t) mutable {
        promise.set_value({std::move(result), t});
      },
      /*post_inline=*/true);
  auto [result, t] = future.get();
  *timing = t;
  return std::move(result);
}

void CnnServable::Enqueue(FrameWork work, FrameDone done, bool post_inline) const {
  StageClock clock;
  if (absl::Status s = CheckRequest(work.task, *work.request); !s.ok()) {
    std::move(done)(s, ServableTiming{});
    return;
  }
  auto job = std::make_unique<BatchJob>();
  job->grid = work.grid;
  job->options = OptionsFor(work.task, *work.request);
  job->deadline = work.deadline;
  job->is_cancelled = work.is_cancelled;
  job->is_superseded = work.is_superseded;
  job->expected = std::move(work.expected);
  const double preprocess_us = clock.LapUs();
  // The batcher calls this on a session thread; `this` outlives it (the caller of Submit holds
  // the servable until `done` has run, and the destructor drains the batcher). `done` itself
  // always runs on the executor (Submit), so the servable is never destroyed on its own session
  // thread.
  job->done = [this, work = std::move(work), done = std::move(done), preprocess_us, post_inline](
                  absl::Status status, engine::FrameResult frame, BatchTiming batch) mutable {
    ServableTiming timing;
    timing.queue_us = batch.queue_us;
    timing.preprocess_us = preprocess_us;
    timing.infer_us = batch.infer_us;
    timing.batch_size = batch.batch_size;
    if (!status.ok()) {
      if (post_inline) {
        std::move(done)(status, timing);
        return;
      }
      // Answered on the worker pool, never on the session thread: `done` may hold the last
      // reference to this servable (its model was unloaded or reloaded while the frame waited),
      // and the destructor joins the session threads — from one of them that threw
      // std::system_error (EDEADLK) and terminated dogserve (found by scripts/soak.py).
      executor_([done = std::move(done), status = std::move(status), timing]() mutable {
        std::move(done)(std::move(status), timing);
      });
      return;
    }
    auto post = [this, work = std::move(work), done = std::move(done), frame = std::move(frame),
                 timing]() mutable {
      absl::StatusOr<FrameResult> result = Postprocess(work, std::move(frame), &timing);
      std::move(done)(std::move(result), timing);
    };
    if (post_inline) {
      post();
    } else {
      executor_(std::move(post));
    }
  };
  // A refusal (queue full, shutting down) calls the job's done inline with UNAVAILABLE.
  batcher_->Submit(std::move(job)).IgnoreError();
}

absl::StatusOr<FrameResult> CnnServable::Postprocess(const FrameWork& work,
                                                     engine::FrameResult frame,
                                                     ServableTiming* timing) const {
  StageClock clock;
  const v1::InferenceRequest& request = *work.request;
  const Grid& grid = *work.grid;
  const bool float_probability = AnswersFloatProbability(request);
  const std::size_t probability_cells =
      float_probability ? frame.dynamic_probability.size() : frame.dynamic_probability_uint8.size();
  if (frame.labels.size() != grid.cell_count() || probability_cells != grid.cell_count()) {
    return absl::InternalError(absl::StrCat("engine returned ", frame.labels.size(), " labels and ",
                                            probability_cells, " probabilities for ",
                                            grid.cell_count(), " cells"));
  }
  const BaselineParams baseline =
      *wire::BaselineParamsFromProto(request.baseline(), baseline_defaults_);
  const ClusterParams clustering =
      *wire::ClusterParamsFromProto(request.clustering(), clustering_defaults_);
  FrameResult result;
  result.labels = std::move(frame.labels);
  result.occupancy_threshold = baseline.occupancy_threshold;
  result.decision_threshold =
      request.has_decision_threshold() ? request.decision_threshold() : info_.decision_threshold();
  absl::StatusOr<DynamicCellClusters> clusters =
      ClusterDynamicCellsSparse(grid.geometry(), LabelBytes(result.labels), clustering);
  if (!clusters.ok()) return clusters.status();
  result.objects = ExtractObjects(grid, *clusters);
  const bool orient = work.task == v1::TASK_ORIENT && frame.orientation.size() == grid.cell_count();
  for (DynamicObject& object : result.objects) {
    object.score = float_probability ? CnnObjectScore(object, frame.dynamic_probability)
                                     : CnnObjectScore(object, frame.dynamic_probability_uint8);
    if (orient) object.heading_cnn_rad = CnnObjectHeading(object, frame.orientation);
  }
  if (request.compare_with_baseline()) {
    absl::StatusOr<BaselineAgreement> agreement =
        CompareWithBaseline(grid, LabelBytes(result.labels), result.objects, baseline, clustering);
    if (!agreement.ok()) return agreement.status();
    result.comparison = *std::move(agreement);
    result.mahalanobis_threshold = baseline.mahalanobis_threshold;
  }
  if (float_probability) {
    result.dynamic_probability = std::move(frame.dynamic_probability);
  } else {
    result.dynamic_probability_uint8 = std::move(frame.dynamic_probability_uint8);
  }
  if (orient && request.include_orientation_plane()) {
    result.orientation = std::move(frame.orientation);
  }
  timing->postprocess_us = clock.LapUs();
  return result;
}

}  // namespace dog::server
