// ONNX model file -> engine Graph + ModelDescription. The bytes are untrusted: any malformed,
// inconsistent or unsupported content yields INVALID_ARGUMENT (never a crash), naming the node,
// op type, tensor or metadata key at fault.
//
// Accepted: opset 13..17 of the default domain; ops Conv, ConvTranspose, MaxPool, Relu, Sigmoid,
// Tanh, Add, Slice, Concat, Softmax, plus Constant (folded into an initializer) and the inference
// no-ops Identity and Dropout. One float32 input N x C x H x W with static C, H, W (N symbolic or
// fixed; the engine runs any batch). Initializers float32 or float16 (raw or typed fields); Slice
// parameters int64/int32. Outputs named "scores" (required) and, when the metadata declares
// orientation heads, "sin" and "cos".
#ifndef DOG_CORE_ENGINE_ONNX_IMPORT_H_
#define DOG_CORE_ENGINE_ONNX_IMPORT_H_

#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "core/engine/graph.h"
#include "core/engine/model_description.h"

namespace dog::engine {

struct ImportedModel {
  Graph graph;  // finalized
  ModelDescription description;
  int scores_output = -1;  // index into graph.outputs
  int sin_output = -1;     // -1 without orientation heads
  int cos_output = -1;
  bool scores_are_probabilities = false;  // "scores" is produced by a channel Softmax
  std::string producer;                   // ONNX producer_name (informational)
};

// Largest model file accepted (the thesis' full-width VGG FCN is ~0.5 GB in fp32).
inline constexpr std::size_t kMaxModelBytes = std::size_t{1} << 30;

absl::StatusOr<ImportedModel> ImportOnnx(std::string_view bytes);
absl::StatusOr<ImportedModel> ImportOnnxFile(const std::string& path);

}  // namespace dog::engine

#endif  // DOG_CORE_ENGINE_ONNX_IMPORT_H_
