#include "server/cnn_loader.h"

#include <chrono>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/engine/registry.h"
#include "server/stage_clock.h"

namespace dog::server {
namespace {

absl::Status Annotate(const CnnLoadRequest& r, const absl::Status& s) {
  return absl::Status(s.code(), absl::StrCat("model \"", r.name, "\" version \"", r.version, "\" (",
                                             r.path, "): ", s.message()));
}

int BytesPerValue(engine::Precision p) {
  return p == engine::Precision::kBf16 || p == engine::Precision::kFp16 ? 2 : 4;
}

}  // namespace

BackendSet::BackendSet()
    : BackendSet([](const std::string& name) { return engine::CreateBackend(name); },
                 [] { return engine::CompiledBackends(); }) {}

BackendSet::BackendSet(Factory factory, CompiledList compiled)
    : factory_(std::move(factory)), compiled_(std::move(compiled)) {}

absl::StatusOr<const engine::Backend*> BackendSet::Get(const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  std::string resolved = name;
  if (name == "auto") {
    resolved = "cpu";
    for (const std::string& compiled : compiled_()) {
      if (compiled == "cuda") {
        if (backends_.count("cuda") != 0) {
          resolved = "cuda";
        } else if (auto cuda = factory_("cuda"); cuda.ok()) {
          backends_["cuda"] = *std::move(cuda);
          resolved = "cuda";
        }
      }
    }
  }
  auto it = backends_.find(resolved);
  if (it != backends_.end()) return it->second.get();
  absl::StatusOr<std::unique_ptr<engine::Backend>> created = factory_(resolved);
  if (!created.ok()) return created.status();
  const engine::Backend* out = created->get();
  backends_[resolved] = *std::move(created);
  return out;
}

absl::StatusOr<std::unique_ptr<engine::HostMemoryPin>> BackendSet::PinHostMemory(
    std::span<std::byte> bytes) {
  std::lock_guard<std::mutex> lock(mu_);
  for (const auto& [name, backend] : backends_) {
    absl::StatusOr<std::unique_ptr<engine::HostMemoryPin>> pin = backend->PinHostMemory(bytes);
    if (!pin.ok() || *pin != nullptr) return pin;
  }
  return nullptr;
}

std::string DeviceLabel(const std::string& backend, int ordinal) {
  return backend == "cpu" ? backend : absl::StrCat(backend, ":", ordinal);
}

int64_t EstimateModelBytes(const engine::ImportedModel& model, engine::Precision precision,
                           int max_batch, int sessions) {
  int64_t weights = 0;
  for (const engine::Node& node : model.graph.nodes) {
    weights += static_cast<int64_t>(node.weights.size() + node.bias.size());
  }
  int64_t activations = 0;
  for (const engine::Value& value : model.graph.values) activations += value.shape.elements();
  const int64_t bytes = BytesPerValue(precision);
  return weights * bytes + activations * max_batch * bytes * sessions;
}

v1::ModelInfo CnnModelInfo(const std::string& name, const std::string& version,
                           const engine::ImportedModel& model, const engine::ModelInfo& engine_info,
                           const ModelSettings& settings) {
  const engine::ModelDescription& d = model.description;
  v1::ModelInfo info;
  info.set_name(name);
  info.set_version(version);
  info.set_architecture(engine::ArchitectureName(d.architecture));
  info.add_tasks(v1::TASK_SEGMENT);
  if (d.has_orientation()) info.add_tasks(v1::TASK_ORIENT);
  info.set_input_encoding(static_cast<uint32_t>(d.encoding.combination));
  info.set_input_range(d.encoding.range_t);
  info.set_discretized_8bit(d.encoding.discretize_8bit);
  info.set_rows(static_cast<uint32_t>(d.rows));
  info.set_cols(static_cast<uint32_t>(d.cols));
  info.set_stride(static_cast<uint32_t>(d.stride));
  for (const std::string& c : d.classes) info.add_classes(c);
  info.set_orientation_heads(d.has_orientation());
  info.set_decision_threshold(d.decision_threshold);
  info.set_backend(engine_info.backend);
  info.set_precision(engine::PrecisionName(engine_info.precision));
  info.set_ready(true);
  auto& p = *info.mutable_parameters();
  p["orientation_heads"] = engine::OrientationHeadsName(d.orientation_heads);
  p["training_data"] = d.training_data;
  p["max_batch"] = absl::StrCat(settings.max_batch);
  p["sessions"] = absl::StrCat(settings.sessions);  // per device
  p["max_queue_delay_us"] = absl::StrCat(settings.max_queue_delay_us);
  p["wait_when_idle"] = settings.wait_when_idle ? "true" : "false";
  p["queue_size"] = absl::StrCat(settings.queue_size);
  p["macs_per_frame"] = absl::StrCat(engine_info.macs_per_sample);
  p["producer"] = model.producer;
  p["clustering"] = "dbscan";
  p["occupancy"] = "pignistic BetP(O) = m(O) + (1 - m(O) - m(F)) / 2 >= occupancy_threshold";
  p["decision"] = "occupied and P(dynamic) >= decision_threshold";
  p["heading_cnn"] =
      "atan2(mean sin a, mean cos a) over the cluster, a = atan2(sin head, cos head) per cell";
  for (const auto& [key, value] : d.metrics) (*info.mutable_test_metrics())[key] = value;
  return info;
}

absl::StatusOr<std::unique_ptr<CnnServable>> LoadCnnServable(const CnnLoadRequest& request,
                                                             BackendSet& backends) {
  const ModelSettings& settings = request.settings;
  absl::StatusOr<engine::ImportedModel> imported = engine::ImportOnnxFile(request.path);
  if (!imported.ok()) return Annotate(request, imported.status());
  const std::string backend_name =
      settings.backend.empty() ? request.server_backend : settings.backend;
  absl::StatusOr<const engine::Backend*> backend = backends.Get(backend_name);
  if (!backend.ok()) return Annotate(request, backend.status());
  const engine::BackendInfo described = (*backend)->Describe();
  engine::LoadOptions options;
  options.max_batch = settings.max_batch;
  if (settings.precision.empty()) {
    if (!described.precisions.empty()) options.precision = described.precisions.front();
  } else {
    absl::StatusOr<engine::Precision> p = engine::ParsePrecision(settings.precision);
    if (!p.ok()) return Annotate(request, p.status());
    options.precision = *p;
  }
  absl::StatusOr<std::vector<int>> ordinals =
      ResolveDevices(settings.devices, described.device_count, described.name, "devices");
  if (!ordinals.ok()) return Annotate(request, ordinals.status());

  // Per device: the weights, then sessions and the warm-up of every (session, batch size) with
  // all-unknown grids.
  const engine::ModelDescription& d = imported->description;
  absl::StatusOr<Grid> blank = Grid::Create(GridGeometry{d.rows, d.cols, 0.15f, 0.0, 0.0});
  if (!blank.ok()) return Annotate(request, blank.status());
  std::vector<DeviceSessions> instances;
  const SteadyTime warm_start = std::chrono::steady_clock::now();
  for (int ordinal : *ordinals) {
    DeviceSessions instance;
    instance.device = DeviceLabel(described.name, ordinal);
    const auto on_device = [&](const absl::Status& st) {
      return Annotate(request, absl::Status(st.code(), absl::StrCat("device ", instance.device,
                                                                    ": ", st.message())));
    };
    options.device = ordinal;
    absl::StatusOr<std::shared_ptr<const engine::Model>> model =
        (*backend)->Load(*imported, options);
    if (!model.ok()) return on_device(model.status());
    instance.model = *std::move(model);
    for (int s = 0; s < settings.sessions; ++s) {
      absl::StatusOr<std::unique_ptr<engine::Session>> session = instance.model->CreateSession();
      if (!session.ok()) return on_device(session.status());
      std::vector<engine::FrameResult> results;
      for (int batch = 1; batch <= settings.max_batch; ++batch) {
        const std::vector<const Grid*> grids(static_cast<std::size_t>(batch), &*blank);
        if (absl::Status st = (*session)->RunFrames(grids, engine::FrameOptions{}, results);
            !st.ok()) {
          return on_device(absl::Status(
              st.code(), absl::StrCat("warm-up at batch ", batch, ": ", st.message())));
        }
      }
      instance.sessions.push_back(*std::move(session));
    }
    instances.push_back(std::move(instance));
  }
  const double warm_ms = MicrosBetween(warm_start, std::chrono::steady_clock::now()) / 1000.0;

  CnnServableParts parts;
  parts.info = CnnModelInfo(request.name, request.version, *imported,
                            instances.front().model->info(), settings);
  (*parts.info.mutable_parameters())["warmup_ms"] = absl::StrCat(warm_ms);
  for (const DeviceSessions& instance : instances) parts.info.add_devices(instance.device);
  parts.memory_bytes =
      EstimateModelBytes(*imported, options.precision, settings.max_batch, settings.sessions) *
      static_cast<int64_t>(instances.size());
  parts.devices = std::move(instances);
  parts.batching =
      Batcher::Options{settings.max_batch, settings.max_queue_delay_us, settings.queue_size,
                       request.max_queue_wait_ms * 1000, settings.wait_when_idle};
  parts.baseline_defaults = request.baseline_defaults;
  parts.clustering_defaults = request.clustering_defaults;
  parts.executor = request.executor;
  parts.observer = request.observer;
  absl::StatusOr<std::unique_ptr<CnnServable>> servable = CnnServable::Create(std::move(parts));
  if (!servable.ok()) return Annotate(request, servable.status());
  return servable;
}

}  // namespace dog::server
