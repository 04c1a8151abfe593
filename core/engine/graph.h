// The engine's network graph: the few ops the FCN family needs (DESIGN §5), every activation a
// 4-D NCHW float tensor whose C, H, W are static and whose batch N is chosen at run time.
// Produced by ImportOnnx (onnx_import.h) and consumed by the backends; immutable once validated.
#ifndef DOG_CORE_ENGINE_GRAPH_H_
#define DOG_CORE_ENGINE_GRAPH_H_

#include <array>
#include <climits>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"

namespace dog::engine {

enum class OpType {
  kConv,           // weights [O, C/g, kh, kw], optional bias [O]
  kConvTranspose,  // weights [C, O/g, kh, kw], optional bias [O]
  kMaxPool,        // kernel, stride, pads; after Finalize ceil mode is folded into the pads
  kRelu,
  kSigmoid,
  kTanh,
  kAdd,      // two inputs of identical shape
  kSlice,    // crop: begin/end per C, H, W, step 1
  kConcat,   // along channels
  kSoftmax,  // along channels (ONNX opset >= 13 semantics, axis 1)
};
const char* OpTypeName(OpType op);

// Static per-sample shape of an activation (batch excluded).
struct Shape {
  int c = 0;
  int h = 0;
  int w = 0;
  int64_t elements() const { return static_cast<int64_t>(c) * h * w; }
  bool operator==(const Shape&) const = default;
};

// Elementwise op applied to the result of a Conv/ConvTranspose (a fusion, set by Simplify).
enum class Activation { kNone, kRelu, kSigmoid, kTanh };

struct Node {
  OpType op = OpType::kRelu;
  std::string name;         // the ONNX node name (error messages, profiles)
  std::vector<int> inputs;  // value ids
  int output = -1;          // value id

  // Conv / ConvTranspose / MaxPool.
  std::array<int, 2> kernel = {1, 1};
  std::array<int, 2> stride = {1, 1};
  std::array<int, 2> dilation = {1, 1};
  std::array<int, 4> pads = {0, 0, 0, 0};  // top, left, bottom, right
  std::array<int, 2> output_padding = {0, 0};
  int group = 1;
  int out_channels = 0;  // Conv / ConvTranspose
  std::vector<float> weights;
  std::vector<float> bias;  // empty: no bias
  Activation activation = Activation::kNone;

  bool ceil_mode = false;  // MaxPool; Finalize folds it into pads and clears it

  // Slice per axis C, H, W with ONNX semantics (negative counts from the end, clamped to the
  // axis); Finalize rewrites them to the canonical 0 <= begin < end <= size.
  std::array<int64_t, 3> begin = {0, 0, 0};
  std::array<int64_t, 3> end = {INT64_MAX, INT64_MAX, INT64_MAX};
};

struct Value {
  std::string name;
  Shape shape;
  int producer = -1;  // node index; -1 for the graph input
};

class Graph {
 public:
  // Built by the importer; Finalize() must be called before use.
  std::vector<Value> values;
  std::vector<Node> nodes;  // topological order after Finalize()
  int input = -1;           // value id of the network input (shape 3 x H x W)
  std::vector<int> outputs;
  std::vector<std::string> output_names;  // parallel to outputs (ONNX names; aliases differ)

  int AddValue(std::string name);

  // Infers every shape from the input's, checks every attribute and weight count, sorts the
  // nodes topologically, fuses a single-consumer Relu/Sigmoid/Tanh into the Conv or
  // ConvTranspose before it and merges chained Slices. INVALID_ARGUMENT naming the node on any
  // inconsistency. Idempotent.
  absl::Status Finalize();

  const Shape& shape(int value) const { return values[value].shape; }
  // Index into outputs of the output called `name`, or -1.
  int FindOutput(const std::string& name) const;
  // Number of multiply-accumulates per sample (for benchmarks and roofline notes).
  int64_t MacsPerSample() const;

 private:
  absl::Status InferShapes();
  absl::Status SortTopologically();
  void FuseActivations();
  void MergeSlices();
  void RemoveDeadNodes();
};

// Limits that keep a hostile model from demanding absurd work or memory at import.
inline constexpr int kMaxChannels = 1 << 16;
inline constexpr int kMaxSpatial = 8192;
inline constexpr int kMaxKernel = 128;
inline constexpr int64_t kMaxElementsPerSample = int64_t{1} << 31;

}  // namespace dog::engine

#endif  // DOG_CORE_ENGINE_GRAPH_H_
