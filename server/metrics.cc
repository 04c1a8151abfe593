#include "server/metrics.h"

#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "prometheus/text_serializer.h"

namespace dog::server {
namespace {

std::string Str(absl::string_view s) { return std::string(s); }

// BatchObserver of one model: pointers into the server's families (owned by the registry, which
// outlives every observer because the server owns both). Thread-safe (prometheus-cpp metrics are;
// the per-device metrics are looked up under mu_).
class ModelObserver final : public BatchObserver {
 public:
  ModelObserver(std::string model, prometheus::Histogram* batch_size, prometheus::Gauge* depth,
                prometheus::Family<prometheus::Counter>* device_frames,
                prometheus::Family<prometheus::Gauge>* device_inflight,
                prometheus::Counter* expired)
      : model_(std::move(model)),
        batch_size_(batch_size),
        depth_(depth),
        device_frames_(device_frames),
        device_inflight_(device_inflight),
        expired_(expired) {}
  void OnQueueDepth(std::size_t depth) override { depth_->Set(static_cast<double>(depth)); }
  void OnDeviceInFlight(const std::string& device, int frames) override {
    For(device).inflight->Set(frames);
  }
  void OnBatch(const std::string& device, int frames, double /*infer_us*/) override {
    batch_size_->Observe(frames);
    For(device).frames->Increment(frames);
  }
  // Cancellations are counted by the handler (dog_rejected_requests_total{reason="cancelled"}).
  void OnDropped(bool deadline_exceeded) override {
    if (deadline_exceeded) expired_->Increment();
  }

 private:
  struct DeviceMetrics {
    prometheus::Counter* frames;
    prometheus::Gauge* inflight;
  };
  DeviceMetrics& For(const std::string& device) {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = devices_.find(device);
    if (it == devices_.end()) {
      const prometheus::Labels labels = {{"model", model_}, {"device", device}};
      it = devices_
               .emplace(device,
                        DeviceMetrics{&device_frames_->Add(labels), &device_inflight_->Add(labels)})
               .first;
    }
    return it->second;
  }

  const std::string model_;
  prometheus::Histogram* batch_size_;
  prometheus::Gauge* depth_;
  prometheus::Family<prometheus::Counter>* device_frames_;
  prometheus::Family<prometheus::Gauge>* device_inflight_;
  prometheus::Counter* expired_;
  std::mutex mu_;
  std::map<std::string, DeviceMetrics> devices_;  // device label -> its metrics
};

}  // namespace

absl::string_view RejectReasonName(RejectReason reason) {
  switch (reason) {
    case RejectReason::kNone:
      return "none";
    case RejectReason::kInvalidGrid:
      return "invalid_grid";
    case RejectReason::kInvalidParameters:
      return "invalid_parameters";
    case RejectReason::kUnknownModel:
      return "unknown_model";
    case RejectReason::kModelUnavailable:
      return "model_unavailable";
    case RejectReason::kQueueFull:
      return "queue_full";
    case RejectReason::kDeadlineExceeded:
      return "deadline_exceeded";
    case RejectReason::kCancelled:
      return "cancelled";
    case RejectReason::kSuperseded:
      return "superseded";
    case RejectReason::kInternal:
      return "internal";
    case RejectReason::kUnauthenticated:
      return "unauthenticated";
  }
  return "internal";
}

absl::string_view GrpcCodeName(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return "OK";
    case grpc::StatusCode::CANCELLED:
      return "CANCELLED";
    case grpc::StatusCode::UNKNOWN:
      return "UNKNOWN";
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND:
      return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS:
      return "ALREADY_EXISTS";
    case grpc::StatusCode::PERMISSION_DENIED:
      return "PERMISSION_DENIED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION:
      return "FAILED_PRECONDITION";
    case grpc::StatusCode::ABORTED:
      return "ABORTED";
    case grpc::StatusCode::OUT_OF_RANGE:
      return "OUT_OF_RANGE";
    case grpc::StatusCode::UNIMPLEMENTED:
      return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL:
      return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE:
      return "UNAVAILABLE";
    case grpc::StatusCode::DATA_LOSS:
      return "DATA_LOSS";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "UNAUTHENTICATED";
    default:
      return "UNKNOWN";
  }
}

ServerMetrics::ServerMetrics()
    : registry_(std::make_shared<prometheus::Registry>()),
      // Latency buckets in seconds: 50 us .. 10 s, roughly x2-2.5 per step.
      duration_buckets_{50e-6, 100e-6, 250e-6, 500e-6, 1e-3, 2.5e-3, 5e-3, 10e-3, 25e-3,
                        50e-3, 100e-3, 250e-3, 500e-3, 1.0,  2.5,    5.0,  10.0},
      object_buckets_{0, 1, 2, 5, 10, 20, 50, 100, 200, 500},
      ratio_buckets_{0.001, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0},
      batch_buckets_{1, 2, 4, 8, 16, 32, 64, 128, 256} {
  batch_size_ = &prometheus::BuildHistogram()
                     .Name("dog_batch_size")
                     .Help("Frames per engine call (dynamic batching), per model.")
                     .Register(*registry_);
  model_queue_depth_ = &prometheus::BuildGauge()
                            .Name("dog_model_queue_depth")
                            .Help("Frames waiting in a model's batching queue.")
                            .Register(*registry_);
  device_frames_ = &prometheus::BuildCounter()
                        .Name("dog_device_frames_total")
                        .Help(
                            "Frames run through a model's engine (device work done), by model "
                            "and device (cpu, cuda:0, cuda:1, ...).")
                        .Register(*registry_);
  device_inflight_ = &prometheus::BuildGauge()
                          .Name("dog_device_inflight_frames")
                          .Help(
                              "Frames a device has taken from a model's queue and not yet "
                              "answered (the load the batcher balances on), by model and device.")
                          .Register(*registry_);
  expired_ = &prometheus::BuildCounter()
                  .Name("dog_expired_requests_total")
                  .Help(
                      "Requests dropped because their deadline passed while queued, before any "
                      "compute, by model and queue (worker, model).")
                  .Register(*registry_);
  stale_ = &prometheus::BuildCounter()
                .Name("dog_stream_stale_frames_dropped_total")
                .Help("Stream frames skipped by latest_wins before compute, by model.")
                .Register(*registry_);
  disagreement_ = &prometheus::BuildHistogram()
                       .Name("dog_cnn_baseline_disagreement_ratio")
                       .Help(
                           "compare_with_baseline: per frame, occupied cells labelled differently "
                           "by the CNN and the baseline / occupied cells.")
                       .Register(*registry_);
  model_memory_ = &prometheus::BuildGauge()
                       .Name("dog_model_memory_bytes")
                       .Help(
                           "Estimated memory held by a loaded model version on one device "
                           "(weights and session buffers; device memory on cuda), bytes.")
                       .Register(*registry_);
  model_loaded_ = &prometheus::BuildGauge()
                       .Name("dog_model_loaded")
                       .Help("1 for every model version being served, with backend and precision.")
                       .Register(*registry_);
  model_loads_ = &prometheus::BuildCounter()
                      .Name("dog_model_loads_total")
                      .Help("Model version load attempts (start, admin RPC, SIGHUP), by result.")
                      .Register(*registry_);
  requests_ = &prometheus::BuildCounter()
                   .Name("dog_requests_total")
                   .Help(
                       "Requests (unary calls and stream frames) answered, by model, RPC and "
                       "gRPC status code.")
                   .Register(*registry_);
  rejected_ = &prometheus::BuildCounter()
                   .Name("dog_rejected_requests_total")
                   .Help("Requests answered without a result, by reason.")
                   .Register(*registry_);
  duration_ = &prometheus::BuildHistogram()
                   .Name("dog_request_duration_seconds")
                   .Help(
                       "Server-side time per request stage (decode, queue, preprocess, infer, "
                       "postprocess, encode, total), seconds.")
                   .Register(*registry_);
  objects_ = &prometheus::BuildHistogram()
                  .Name("dog_objects_per_frame")
                  .Help("Dynamic objects found per answered frame.")
                  .Register(*registry_);
  dynamic_ratio_ = &prometheus::BuildHistogram()
                        .Name("dog_dynamic_cell_ratio")
                        .Help(
                            "Per answered frame: dynamic cells / occupied cells (frames with "
                            "no occupied cell are not observed).")
                        .Register(*registry_);
  inflight_ = &prometheus::BuildGauge()
                   .Name("dog_inflight_requests")
                   .Help("Requests and stream frames received and not yet answered.")
                   .Register(*registry_)
                   .Add({});
  streams_active_ = &prometheus::BuildGauge()
                         .Name("dog_stream_active")
                         .Help("Open Stream calls.")
                         .Register(*registry_)
                         .Add({});
  queue_depth_ = &prometheus::BuildGauge()
                      .Name("dog_queue_depth")
                      .Help("Requests waiting in the worker queue.")
                      .Register(*registry_)
                      .Add({});
}

std::string ServerMetrics::SerializeText() const {
  const prometheus::TextSerializer serializer;
  return serializer.Serialize(registry_->Collect());
}

void ServerMetrics::CountRequest(absl::string_view model, absl::string_view rpc,
                                 grpc::StatusCode code) {
  requests_->Add({{"model", Str(model)}, {"rpc", Str(rpc)}, {"code", Str(GrpcCodeName(code))}})
      .Increment();
}

void ServerMetrics::CountRejected(RejectReason reason) {
  if (reason == RejectReason::kNone) return;
  rejected_->Add({{"reason", Str(RejectReasonName(reason))}}).Increment();
}

void ServerMetrics::ObserveTiming(absl::string_view model, absl::string_view rpc,
                                  const v1::StageTiming& timing) {
  const std::pair<const char*, double> stages[] = {{"decode", timing.decode_us()},
                                                   {"queue", timing.queue_us()},
                                                   {"preprocess", timing.preprocess_us()},
                                                   {"infer", timing.infer_us()},
                                                   {"postprocess", timing.postprocess_us()},
                                                   {"encode", timing.encode_us()},
                                                   {"total", timing.total_us()}};
  for (const auto& [stage, us] : stages) {
    duration_->Add({{"model", Str(model)}, {"rpc", Str(rpc)}, {"stage", stage}}, duration_buckets_)
        .Observe(us * 1e-6);
  }
}

void ServerMetrics::ObserveFrame(absl::string_view model, std::size_t objects,
                                 std::size_t dynamic_cells, std::size_t occupied_cells) {
  objects_->Add({{"model", Str(model)}}, object_buckets_).Observe(static_cast<double>(objects));
  if (occupied_cells > 0) {
    dynamic_ratio_->Add({{"model", Str(model)}}, ratio_buckets_)
        .Observe(static_cast<double>(dynamic_cells) / static_cast<double>(occupied_cells));
  }
}

std::shared_ptr<BatchObserver> ServerMetrics::ForModel(const std::string& model) {
  return std::make_shared<ModelObserver>(
      model, &batch_size_->Add({{"model", model}}, batch_buckets_),
      &model_queue_depth_->Add({{"model", model}}), device_frames_, device_inflight_,
      &expired_->Add({{"model", model}, {"queue", "model"}}));
}

void ServerMetrics::CountExpired(absl::string_view model, absl::string_view queue) {
  expired_->Add({{"model", Str(model)}, {"queue", Str(queue)}}).Increment();
}

void ServerMetrics::CountStale(absl::string_view model) {
  stale_->Add({{"model", Str(model)}}).Increment();
}

void ServerMetrics::ObserveComparison(absl::string_view model, double disagreement_ratio) {
  disagreement_->Add({{"model", Str(model)}}, ratio_buckets_).Observe(disagreement_ratio);
}

void ServerMetrics::ModelLoaded(const std::string& model, const std::string& version,
                                const std::string& backend, const std::string& precision,
                                const std::vector<std::string>& devices, int64_t bytes_per_device) {
  ModelUnloaded(model, version);  // a reload may change backend, precision or devices
  std::lock_guard<std::mutex> lock(loaded_mu_);
  LoadedGauges& gauges = loaded_[{model, version}];
  for (const std::string& device : devices) {
    prometheus::Gauge& memory =
        model_memory_->Add({{"model", model}, {"version", version}, {"device", device}});
    memory.Set(static_cast<double>(bytes_per_device));
    gauges.memory.push_back(&memory);
  }
  gauges.loaded = &model_loaded_->Add(
      {{"model", model}, {"version", version}, {"backend", backend}, {"precision", precision}});
  gauges.loaded->Set(1);
}

void ServerMetrics::ModelUnloaded(const std::string& model, const std::string& version) {
  std::lock_guard<std::mutex> lock(loaded_mu_);
  auto it = loaded_.find({model, version});
  if (it == loaded_.end()) return;
  for (prometheus::Gauge* memory : it->second.memory) model_memory_->Remove(memory);
  model_loaded_->Remove(it->second.loaded);
  loaded_.erase(it);
}

void ServerMetrics::CountModelLoad(const std::string& model, bool ok) {
  model_loads_->Add({{"model", model}, {"result", ok ? "ok" : "failed"}}).Increment();
}

}  // namespace dog::server
