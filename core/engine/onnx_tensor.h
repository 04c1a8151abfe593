// Decoding of ONNX TensorProto payloads (initializers, Constant values) for the importer.
// Internal to core/engine.
#ifndef DOG_CORE_ENGINE_ONNX_TENSOR_H_
#define DOG_CORE_ENGINE_ONNX_TENSOR_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "onnx/onnx_pb.h"

namespace dog::engine {

inline constexpr int64_t kMaxInitializerElements = int64_t{1} << 28;

// A decoded initializer or Constant: float data for weights, int64 for Slice parameters.
struct ConstTensor {
  std::vector<int64_t> dims;
  std::vector<float> f;
  std::vector<int64_t> i;
  bool is_float = false;
};

// IEEE binary16 bits -> float (exact, subnormals and infinities included).
float HalfToFloat(uint16_t h);

// float32, float16 (raw or int32_data), int64, int32; INVALID_ARGUMENT naming `what` and the
// tensor otherwise, or when the payload size does not match the dimensions.
absl::StatusOr<ConstTensor> DecodeTensor(const onnx::TensorProto& t, const std::string& what);

}  // namespace dog::engine

#endif  // DOG_CORE_ENGINE_ONNX_TENSOR_H_
