#include "core/engine/backend.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace dog::engine {

const char* PrecisionName(Precision precision) {
  switch (precision) {
    case Precision::kFp32:
      return "fp32";
    case Precision::kTf32:
      return "tf32";
    case Precision::kBf16:
      return "bf16";
    case Precision::kFp16:
      return "fp16";
  }
  return "?";
}

absl::StatusOr<Precision> ParsePrecision(std::string_view name) {
  for (Precision p : {Precision::kFp32, Precision::kTf32, Precision::kBf16, Precision::kFp16}) {
    if (name == PrecisionName(p)) return p;
  }
  return absl::InvalidArgumentError(
      absl::StrCat("precision '", std::string(name), "' is not one of fp32, tf32, bf16, fp16"));
}

absl::StatusOr<DeviceTimes> Session::TimeOnDevice(int /*batch*/, int /*repeats*/) {
  return absl::UnimplementedError(
      "device timing is not implemented by this backend; time Run or RunFrames instead");
}

absl::StatusOr<std::unique_ptr<HostMemoryPin>> Backend::PinHostMemory(
    std::span<std::byte> /*bytes*/) const {
  return nullptr;
}

ModelInfo ModelInfo::From(const ImportedModel& model, std::string backend,
                          const LoadOptions& opts) {
  ModelInfo info;
  info.backend = std::move(backend);
  info.precision = opts.precision;
  info.max_batch = opts.max_batch;
  info.description = model.description;
  info.input = model.graph.shape(model.graph.input);
  for (std::size_t k = 0; k < model.graph.outputs.size(); ++k) {
    info.output_names.push_back(model.graph.output_names[k]);
    info.output_shapes.push_back(model.graph.shape(model.graph.outputs[k]));
  }
  info.scores_output = model.scores_output;
  info.sin_output = model.sin_output;
  info.cos_output = model.cos_output;
  info.scores_are_probabilities = model.scores_are_probabilities;
  info.macs_per_sample = model.graph.MacsPerSample();
  return info;
}

absl::Status CheckRunArguments(const ModelInfo& info, std::span<const float> input, int batch) {
  if (batch < 1 || batch > info.max_batch) {
    return absl::InvalidArgumentError(
        absl::StrCat("batch ", batch, " is outside 1..", info.max_batch, " (max_batch)"));
  }
  const auto expect = static_cast<std::size_t>(batch) * info.input.elements();
  if (input.size() != expect) {
    return absl::InvalidArgumentError(absl::StrCat("input has ", input.size(), " values; expected ",
                                                   expect, " (", batch, " x ", info.input.c, " x ",
                                                   info.input.h, " x ", info.input.w, ")"));
  }
  return absl::OkStatus();
}

absl::Status CheckTimeArguments(const ModelInfo& info, int batch, int repeats) {
  if (batch < 1 || batch > info.max_batch) {
    return absl::InvalidArgumentError(
        absl::StrCat("batch must be in 1..", info.max_batch, ", got ", batch));
  }
  if (repeats < 1) return absl::InvalidArgumentError("repeats must be >= 1");
  return absl::OkStatus();
}

absl::Status CheckFrameArguments(const ModelInfo& info, std::span<const Grid* const> grids,
                                 const FrameOptions& options) {
  const int batch = static_cast<int>(grids.size());
  if (batch < 1 || batch > info.max_batch) {
    return absl::InvalidArgumentError(
        absl::StrCat("frame batch ", batch, " is outside 1..", info.max_batch, " (max_batch)"));
  }
  for (const Grid* g : grids) {
    if (g == nullptr) return absl::InvalidArgumentError("null grid");
    if (g->rows() != info.description.rows || g->cols() != info.description.cols) {
      return absl::InvalidArgumentError(
          absl::StrCat("grid is ", g->rows(), " x ", g->cols(), " cells; the model serves ",
                       info.description.rows, " x ", info.description.cols));
    }
  }
  if (!std::isfinite(options.occupancy_threshold) || options.occupancy_threshold < 0.0f ||
      options.occupancy_threshold > 1.0f) {
    return absl::InvalidArgumentError("occupancy_threshold must be in [0, 1]");
  }
  if (options.decision_threshold &&
      (!std::isfinite(*options.decision_threshold) || *options.decision_threshold < 0.0f ||
       *options.decision_threshold > 1.0f)) {
    return absl::InvalidArgumentError("decision_threshold must be in [0, 1]");
  }
  return absl::OkStatus();
}

}  // namespace dog::engine
