// The server's Prometheus metrics (docs/metrics.md). Owns its registry; the Exposer (HTTP
// endpoint) is separate so tests can read the text without a port. Label values come from
// bounded sets only (model names of loaded models or "unknown", RPC names, status code names,
// stage names, reject reasons) — never from request contents. Thread-safe.
#ifndef DOG_SERVER_METRICS_H_
#define DOG_SERVER_METRICS_H_

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/string_view.h"
#include "dog/v1/inference.pb.h"
#include "grpcpp/support/status_code_enum.h"
#include "prometheus/counter.h"
#include "prometheus/family.h"
#include "prometheus/gauge.h"
#include "prometheus/histogram.h"
#include "prometheus/registry.h"
#include "server/batcher.h"

namespace dog::server {

// Why a request got no result; the `reason` label of dog_rejected_requests_total.
enum class RejectReason {
  kNone,
  kInvalidGrid,        // grid failed decoding or validation
  kInvalidParameters,  // thresholds / clustering parameters out of range
  kUnknownModel,       // named model or version is not loaded
  kModelUnavailable,   // no model for the task is loaded
  kQueueFull,          // worker queue full
  kDeadlineExceeded,   // deadline passed before compute started
  kCancelled,          // client cancelled before compute started
  kSuperseded,         // stream latest_wins skipped the frame
  kInternal,           // server bug
  kUnauthenticated,    // missing or wrong bearer token (UNAUTHENTICATED / PERMISSION_DENIED)
};
absl::string_view RejectReasonName(RejectReason reason);

// Name of a gRPC status code as used in the `code` label: "OK", "INVALID_ARGUMENT", ...
absl::string_view GrpcCodeName(grpc::StatusCode code);

class ServerMetrics {
 public:
  ServerMetrics();

  std::shared_ptr<prometheus::Registry> registry() const { return registry_; }
  // The registry in the Prometheus text exposition format (what /metrics serves).
  std::string SerializeText() const;

  void CountRequest(absl::string_view model, absl::string_view rpc, grpc::StatusCode code);
  void CountRejected(RejectReason reason);
  // Observes every stage of `timing` (microseconds on the wire, seconds in the histogram).
  void ObserveTiming(absl::string_view model, absl::string_view rpc, const v1::StageTiming& timing);
  // Domain metrics of one answered frame.
  void ObserveFrame(absl::string_view model, std::size_t objects, std::size_t dynamic_cells,
                    std::size_t occupied_cells);

  // The batcher observer of model `model` (label values: the configured model name): batch
  // sizes, model queue depth, frames run on the device, frames dropped before device work.
  std::shared_ptr<BatchObserver> ForModel(const std::string& model);
  // A frame that expired waiting in `queue` ("worker" or "model"); `model` as for CountRequest.
  void CountExpired(absl::string_view model, absl::string_view queue);
  // A latest_wins stream frame skipped before compute.
  void CountStale(absl::string_view model);
  // compare_with_baseline: the frame's disagreement ratio.
  void ObserveComparison(absl::string_view model, double disagreement_ratio);
  // Model (version) lifecycle: a successful load sets dog_model_memory_bytes (one series per
  // device) and dog_model_loaded; an unload removes them; every attempt counts in
  // dog_model_loads_total.
  void ModelLoaded(const std::string& model, const std::string& version, const std::string& backend,
                   const std::string& precision, const std::vector<std::string>& devices,
                   int64_t bytes_per_device);
  void ModelUnloaded(const std::string& model, const std::string& version);
  void CountModelLoad(const std::string& model, bool ok);

  prometheus::Gauge& inflight() { return *inflight_; }
  prometheus::Gauge& streams_active() { return *streams_active_; }
  prometheus::Gauge& queue_depth() { return *queue_depth_; }

 private:
  std::shared_ptr<prometheus::Registry> registry_;
  const prometheus::Histogram::BucketBoundaries duration_buckets_;
  const prometheus::Histogram::BucketBoundaries object_buckets_;
  const prometheus::Histogram::BucketBoundaries ratio_buckets_;
  prometheus::Family<prometheus::Counter>* requests_;
  prometheus::Family<prometheus::Counter>* rejected_;
  prometheus::Family<prometheus::Histogram>* duration_;
  prometheus::Family<prometheus::Histogram>* objects_;
  prometheus::Family<prometheus::Histogram>* dynamic_ratio_;
  prometheus::Family<prometheus::Histogram>* batch_size_;
  prometheus::Family<prometheus::Gauge>* model_queue_depth_;
  prometheus::Family<prometheus::Counter>* device_frames_;
  prometheus::Family<prometheus::Gauge>* device_inflight_;
  prometheus::Family<prometheus::Counter>* expired_;
  prometheus::Family<prometheus::Counter>* stale_;
  prometheus::Family<prometheus::Histogram>* disagreement_;
  prometheus::Family<prometheus::Gauge>* model_memory_;
  prometheus::Family<prometheus::Gauge>* model_loaded_;
  prometheus::Family<prometheus::Counter>* model_loads_;
  const prometheus::Histogram::BucketBoundaries batch_buckets_;
  struct LoadedGauges {
    prometheus::Gauge* loaded = nullptr;
    std::vector<prometheus::Gauge*> memory;  // one per device
  };
  std::mutex loaded_mu_;  // guards loaded_ and the add/remove pairs of the model gauges
  std::map<std::pair<std::string, std::string>, LoadedGauges> loaded_;
  prometheus::Gauge* inflight_;
  prometheus::Gauge* streams_active_;
  prometheus::Gauge* queue_depth_;
};

}  // namespace dog::server

#endif  // DOG_SERVER_METRICS_H_
