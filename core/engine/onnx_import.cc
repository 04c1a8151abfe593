#include "core/engine/onnx_import.h"

#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/engine/onnx_tensor.h"
#include "onnx/onnx_pb.h"

namespace dog::engine {
namespace {

constexpr int kMinOpset = 13;
constexpr int kMaxOpset = 17;

class Importer {
 public:
  absl::StatusOr<ImportedModel> Run(const onnx::ModelProto& model);

 private:
  absl::Status CheckOpset(const onnx::ModelProto& model);
  absl::Status ReadInitializers(const onnx::GraphProto& g);
  absl::Status ReadInput(const onnx::GraphProto& g);
  absl::Status ReadNode(const onnx::NodeProto& n);
  absl::Status ReadConvLike(const onnx::NodeProto& n, Node& node, bool transpose);
  absl::Status ReadPool(const onnx::NodeProto& n, Node& node);
  absl::Status ReadSlice(const onnx::NodeProto& n, Node& node);
  absl::StatusOr<int> Activation(const onnx::NodeProto& n, const std::string& name);
  const ConstTensor* Constant(const std::string& name) const {
    auto it = constants_.find(name);
    return it == constants_.end() ? nullptr : &it->second;
  }

  Graph graph_;
  std::map<std::string, ConstTensor> constants_;
  std::map<std::string, int> value_ids_;
};

absl::Status NodeError(const onnx::NodeProto& n, const std::string& msg) {
  return absl::InvalidArgumentError(absl::StrCat(n.op_type(), " node '", n.name(), "': ", msg));
}

const onnx::AttributeProto* FindAttr(const onnx::NodeProto& n, const char* name) {
  for (const auto& a : n.attribute()) {
    if (a.name() == name) return &a;
  }
  return nullptr;
}

// Reads an INTS attribute of exactly `count` values in [lo, hi] into out (unchanged if absent).
template <std::size_t N>
absl::Status ReadInts(const onnx::NodeProto& n, const char* name, std::size_t count, int lo, int hi,
                      std::array<int, N>& out) {
  const onnx::AttributeProto* a = FindAttr(n, name);
  if (a == nullptr) return absl::OkStatus();
  if (static_cast<std::size_t>(a->ints_size()) != count) {
    return NodeError(n, absl::StrCat("attribute '", name, "' has ", a->ints_size(),
                                     " values; expected ", count, " (2-D only)"));
  }
  for (std::size_t k = 0; k < count; ++k) {
    const int64_t v = a->ints(static_cast<int>(k));
    if (v < lo || v > hi) {
      return NodeError(
          n, absl::StrCat("attribute '", name, "' value ", v, " is outside [", lo, ", ", hi, "]"));
    }
    out[k] = static_cast<int>(v);
  }
  return absl::OkStatus();
}

absl::StatusOr<int64_t> ReadInt(const onnx::NodeProto& n, const char* name, int64_t fallback) {
  const onnx::AttributeProto* a = FindAttr(n, name);
  if (a == nullptr) return fallback;
  if (a->type() != onnx::AttributeProto::INT) {
    return NodeError(n, absl::StrCat("attribute '", name, "' is not an integer"));
  }
  return a->i();
}

absl::Status CheckAutoPad(const onnx::NodeProto& n) {
  const onnx::AttributeProto* a = FindAttr(n, "auto_pad");
  if (a == nullptr || a->s() == "NOTSET" || a->s() == "VALID") return absl::OkStatus();
  return NodeError(n,
                   absl::StrCat("auto_pad '", a->s(), "' is not supported; export explicit pads"));
}

absl::Status Importer::CheckOpset(const onnx::ModelProto& model) {
  int version = -1;
  for (const auto& op : model.opset_import()) {
    if (op.domain().empty() || op.domain() == "ai.onnx") version = static_cast<int>(op.version());
  }
  if (version < kMinOpset || version > kMaxOpset) {
    return absl::InvalidArgumentError(absl::StrCat(
        "model opset ", version, " is not supported; export with opset ", kMinOpset, "..",
        kMaxOpset, " (Softmax before 13 normalises over C x H x W, not per cell)"));
  }
  return absl::OkStatus();
}

absl::Status Importer::ReadInitializers(const onnx::GraphProto& g) {
  for (const auto& t : g.initializer()) {
    auto decoded = DecodeTensor(t, "initializer");
    if (!decoded.ok()) return decoded.status();
    constants_[t.name()] = *std::move(decoded);
  }
  return absl::OkStatus();
}

absl::Status Importer::ReadInput(const onnx::GraphProto& g) {
  const onnx::ValueInfoProto* input = nullptr;
  for (const auto& vi : g.input()) {
    if (constants_.count(vi.name()) != 0) continue;  // initializers listed as inputs (IR < 4)
    if (input != nullptr) {
      return absl::InvalidArgumentError(
          absl::StrCat("model has more than one input ('", input->name(), "', '", vi.name(), "')"));
    }
    input = &vi;
  }
  if (input == nullptr) return absl::InvalidArgumentError("model has no input");
  const std::string where = absl::StrCat("model input '", input->name(), "'");
  if (!input->type().has_tensor_type() ||
      input->type().tensor_type().elem_type() != onnx::TensorProto::FLOAT) {
    return absl::InvalidArgumentError(absl::StrCat(where, " must be a float32 tensor"));
  }
  const auto& shape = input->type().tensor_type().shape();
  if (shape.dim_size() != 4) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, " has rank ", shape.dim_size(), "; expected N x C x H x W"));
  }
  int dims[3];
  for (int k = 1; k < 4; ++k) {
    const auto& d = shape.dim(k);
    if (!d.has_dim_value() || d.dim_value() < 1 || d.dim_value() > kMaxSpatial) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, " dimension ", k, " must be static and in [1, ", kMaxSpatial, "]"));
    }
    dims[k - 1] = static_cast<int>(d.dim_value());
  }
  graph_.input = graph_.AddValue(input->name());
  graph_.values[graph_.input].shape = Shape{dims[0], dims[1], dims[2]};
  value_ids_[input->name()] = graph_.input;
  return absl::OkStatus();
}

absl::StatusOr<int> Importer::Activation(const onnx::NodeProto& n, const std::string& name) {
  auto it = value_ids_.find(name);
  if (it != value_ids_.end()) return it->second;
  if (constants_.count(name) != 0) {
    return NodeError(
        n, absl::StrCat("input '", name, "' is a constant; only activations are supported here"));
  }
  // Not produced yet: nodes may come in any order; Finalize checks that something produces it.
  const int id = graph_.AddValue(name);
  value_ids_[name] = id;
  return id;
}

absl::Status Importer::ReadConvLike(const onnx::NodeProto& n, Node& node, bool transpose) {
  if (n.input_size() < 2 || n.input_size() > 3) return NodeError(n, "expects 2 or 3 inputs");
  const ConstTensor* w = Constant(n.input(1));
  if (w == nullptr || !w->is_float || w->dims.size() != 4) {
    return NodeError(n, "weights must be a 4-D float initializer");
  }
  if (auto s = CheckAutoPad(n); !s.ok()) return s;
  if (FindAttr(n, "output_shape") != nullptr) {
    return NodeError(n, "attribute 'output_shape' is not supported; use pads/output_padding");
  }
  auto group = ReadInt(n, "group", 1);
  if (!group.ok()) return group.status();
  if (*group < 1 || *group > kMaxChannels) return NodeError(n, "group out of range");
  node.group = static_cast<int>(*group);
  for (int k = 0; k < 4; ++k) {
    if (w->dims[k] < 1 || w->dims[k] > (k < 2 ? kMaxChannels : kMaxKernel)) {
      return NodeError(n, "weight dimensions out of range");
    }
  }
  node.out_channels = static_cast<int>(transpose ? w->dims[1] * node.group : w->dims[0]);
  node.kernel = {static_cast<int>(w->dims[2]), static_cast<int>(w->dims[3])};
  std::array<int, 2> declared = node.kernel;
  if (auto s = ReadInts(n, "kernel_shape", 2, 1, kMaxKernel, declared); !s.ok()) return s;
  if (declared != node.kernel) return NodeError(n, "kernel_shape disagrees with the weights");
  if (auto s = ReadInts(n, "strides", 2, 1, kMaxKernel, node.stride); !s.ok()) return s;
  if (auto s = ReadInts(n, "dilations", 2, 1, kMaxKernel, node.dilation); !s.ok()) return s;
  if (auto s = ReadInts(n, "pads", 4, 0, kMaxKernel * kMaxKernel, node.pads); !s.ok()) return s;
  // ONNX pads are [top, left, bottom, right] = [x1_begin, x2_begin, x1_end, x2_end]: as stored.
  if (transpose) {
    if (auto s = ReadInts(n, "output_padding", 2, 0, kMaxKernel, node.output_padding); !s.ok()) {
      return s;
    }
  }
  node.weights = w->f;
  // The input channel count is checked against the weights in Graph::Finalize.
  if (n.input_size() == 3 && !n.input(2).empty()) {
    const ConstTensor* b = Constant(n.input(2));
    if (b == nullptr || !b->is_float || b->dims.size() != 1) {
      return NodeError(n, "bias must be a 1-D float initializer");
    }
    node.bias = b->f;
  }
  return absl::OkStatus();
}

absl::Status Importer::ReadPool(const onnx::NodeProto& n, Node& node) {
  if (n.output_size() > 1 && !n.output(1).empty()) {
    return NodeError(n, "the Indices output is not supported");
  }
  if (auto s = CheckAutoPad(n); !s.ok()) return s;
  if (FindAttr(n, "kernel_shape") == nullptr) return NodeError(n, "kernel_shape is required");
  if (auto s = ReadInts(n, "kernel_shape", 2, 1, kMaxKernel, node.kernel); !s.ok()) return s;
  node.stride = {1, 1};
  if (auto s = ReadInts(n, "strides", 2, 1, kMaxKernel, node.stride); !s.ok()) return s;
  if (auto s = ReadInts(n, "pads", 4, 0, kMaxKernel, node.pads); !s.ok()) return s;
  std::array<int, 2> dil = {1, 1};
  if (auto s = ReadInts(n, "dilations", 2, 1, kMaxKernel, dil); !s.ok()) return s;
  if (dil[0] != 1 || dil[1] != 1) return NodeError(n, "dilated pooling is not supported");
  auto ceil = ReadInt(n, "ceil_mode", 0);
  if (!ceil.ok()) return ceil.status();
  node.ceil_mode = *ceil != 0;
  return absl::OkStatus();
}

absl::Status Importer::ReadSlice(const onnx::NodeProto& n, Node& node) {
  if (n.input_size() < 3 || n.input_size() > 5) return NodeError(n, "expects 3 to 5 inputs");
  const ConstTensor* params[4] = {nullptr, nullptr, nullptr, nullptr};
  for (int k = 1; k < n.input_size(); ++k) {
    // An empty name omits an optional input; starts and ends are required (fuzz_onnx_import
    // found that an empty name here left them null and dereferenced them below).
    if (n.input(k).empty() && k <= 2) {
      return NodeError(n, "inputs 'starts' and 'ends' are required");
    }
    if (n.input(k).empty()) continue;
    params[k - 1] = Constant(n.input(k));
    if (params[k - 1] == nullptr || params[k - 1]->is_float || params[k - 1]->dims.size() != 1) {
      return NodeError(
          n, absl::StrCat("input '", n.input(k), "' must be a constant 1-D integer tensor"));
    }
  }
  const auto& starts = params[0]->i;
  const auto& ends = params[1]->i;
  if (starts.size() != ends.size() || starts.empty() || starts.size() > 4) {
    return NodeError(n, "starts and ends must have the same 1..4 values");
  }
  std::vector<int64_t> axes(starts.size());
  for (std::size_t k = 0; k < axes.size(); ++k) axes[k] = static_cast<int64_t>(k);
  if (params[2] != nullptr) axes = params[2]->i;
  if (axes.size() != starts.size()) return NodeError(n, "axes must match starts");
  if (params[3] != nullptr) {
    if (params[3]->i.size() != starts.size()) return NodeError(n, "steps must match starts");
    for (int64_t s : params[3]->i) {
      if (s != 1) return NodeError(n, "only step 1 is supported");
    }
  }
  std::array<bool, 4> seen = {false, false, false, false};
  for (std::size_t k = 0; k < axes.size(); ++k) {
    int64_t axis = axes[k] < 0 ? axes[k] + 4 : axes[k];
    if (axis < 0 || axis > 3 || seen[axis]) return NodeError(n, "axes out of range or repeated");
    seen[axis] = true;
    if (axis == 0) {
      if (starts[k] != 0 || ends[k] < std::numeric_limits<int32_t>::max()) {
        return NodeError(n, "slicing the batch axis is not supported");
      }
      continue;
    }
    node.begin[axis - 1] = starts[k];
    node.end[axis - 1] = ends[k];
  }
  return absl::OkStatus();
}

absl::Status Importer::ReadNode(const onnx::NodeProto& n) {
  if (!n.domain().empty() && n.domain() != "ai.onnx") {
    return NodeError(n, absl::StrCat("op domain '", n.domain(), "' is not supported"));
  }
  const std::string& op = n.op_type();
  if (n.output_size() < 1 || n.output(0).empty()) return NodeError(n, "has no output");
  if (op == "Constant") {
    const onnx::AttributeProto* v = FindAttr(n, "value");
    if (v == nullptr || !v->has_t())
      return NodeError(n, "only the 'value' tensor form is supported");
    auto decoded = DecodeTensor(v->t(), "Constant");
    if (!decoded.ok()) return decoded.status();
    constants_[n.output(0)] = *std::move(decoded);
    return absl::OkStatus();
  }
  if (n.input_size() < 1) return NodeError(n, "has no input");
  if (op == "Identity" || op == "Dropout") {
    for (int k = 1; k < n.output_size(); ++k) {
      if (!n.output(k).empty()) return NodeError(n, "the mask output is not supported");
    }
    auto in = Activation(n, n.input(0));
    if (!in.ok()) return in.status();
    if (value_ids_.count(n.output(0)) != 0) return NodeError(n, "output name defined twice");
    value_ids_[n.output(0)] = *in;  // alias
    return absl::OkStatus();
  }
  Node node;
  node.name = n.name();
  int activations = 1;
  if (op == "Conv" || op == "ConvTranspose") {
    node.op = op == "Conv" ? OpType::kConv : OpType::kConvTranspose;
    if (auto s = ReadConvLike(n, node, node.op == OpType::kConvTranspose); !s.ok()) return s;
  } else if (op == "MaxPool") {
    node.op = OpType::kMaxPool;
    if (auto s = ReadPool(n, node); !s.ok()) return s;
  } else if (op == "Relu" || op == "Sigmoid" || op == "Tanh") {
    node.op = op == "Relu" ? OpType::kRelu : op == "Sigmoid" ? OpType::kSigmoid : OpType::kTanh;
  } else if (op == "Add") {
    node.op = OpType::kAdd;
    activations = 2;
  } else if (op == "Slice") {
    node.op = OpType::kSlice;
    if (auto s = ReadSlice(n, node); !s.ok()) return s;
  } else if (op == "Concat" || op == "Softmax") {
    node.op = op == "Concat" ? OpType::kConcat : OpType::kSoftmax;
    auto axis = ReadInt(n, "axis", op == "Softmax" ? -1 : 1);
    if (!axis.ok()) return axis.status();
    if (*axis != 1 && *axis != -3) {
      return NodeError(n, absl::StrCat("axis ", *axis, " is not supported (channels only: 1)"));
    }
    activations = op == "Concat" ? n.input_size() : 1;
  } else {
    return NodeError(n, absl::StrCat("unsupported op type '", op, "'"));
  }
  if (n.input_size() < activations) return NodeError(n, "missing inputs");
  for (int k = 0; k < activations; ++k) {
    auto in = Activation(n, n.input(k));
    if (!in.ok()) return in.status();
    node.inputs.push_back(*in);
  }
  if (node.op != OpType::kConv && node.op != OpType::kConvTranspose && node.op != OpType::kSlice &&
      n.input_size() != activations) {
    return NodeError(n, "unexpected extra inputs");
  }
  for (int k = 1; k < n.output_size(); ++k) {
    if (!n.output(k).empty() && node.op != OpType::kMaxPool) {
      return NodeError(n, "has more than one output");
    }
  }
  auto it = value_ids_.find(n.output(0));
  if (it == value_ids_.end()) {
    node.output = graph_.AddValue(n.output(0));
    value_ids_[n.output(0)] = node.output;
  } else {
    node.output = it->second;  // referenced earlier by a node listed before its producer
  }
  graph_.nodes.push_back(std::move(node));
  return absl::OkStatus();
}

absl::StatusOr<ImportedModel> Importer::Run(const onnx::ModelProto& model) {
  if (auto s = CheckOpset(model); !s.ok()) return s;
  if (!model.has_graph()) return absl::InvalidArgumentError("model has no graph");
  const onnx::GraphProto& g = model.graph();
  if (auto s = ReadInitializers(g); !s.ok()) return s;
  if (auto s = ReadInput(g); !s.ok()) return s;
  for (const auto& n : g.node()) {
    if (auto s = ReadNode(n); !s.ok()) return s;
  }
  ImportedModel out;
  for (const auto& o : g.output()) {
    auto it = value_ids_.find(o.name());
    if (it == value_ids_.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat("model output '", o.name(), "' is produced by no node"));
    }
    graph_.outputs.push_back(it->second);
    graph_.output_names.push_back(o.name());
    const int index = static_cast<int>(graph_.outputs.size()) - 1;
    if (o.name() == "scores") out.scores_output = index;
    if (o.name() == "sin") out.sin_output = index;
    if (o.name() == "cos") out.cos_output = index;
  }
  if (auto s = graph_.Finalize(); !s.ok()) return s;

  std::map<std::string, std::string> props;
  for (const auto& p : model.metadata_props()) {
    if (!props.emplace(p.key(), p.value()).second) {
      return absl::InvalidArgumentError(
          absl::StrCat("model metadata key '", p.key(), "' appears twice"));
    }
  }
  auto desc = ParseModelDescription(props);
  if (!desc.ok()) return desc.status();
  out.description = *std::move(desc);
  const ModelDescription& d = out.description;
  const Shape in = graph_.shape(graph_.input);
  if (in.c != kEncodedChannels || in.h != d.padded_rows() || in.w != d.padded_cols()) {
    return absl::InvalidArgumentError(
        absl::StrCat("model input is ", in.c, " x ", in.h, " x ", in.w, "; the metadata (dog.rows ",
                     d.rows, ", dog.cols ", d.cols, ", dog.stride ", d.stride, ") needs ",
                     kEncodedChannels, " x ", d.padded_rows(), " x ", d.padded_cols()));
  }
  if (out.scores_output < 0) return absl::InvalidArgumentError("model has no output 'scores'");
  auto check_output = [&](int index, const char* name, int channels) -> absl::Status {
    if (index < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("model has no output '", name, "' but dog.orientation_heads is '",
                       OrientationHeadsName(d.orientation_heads), "'"));
    }
    const Shape s = graph_.shape(graph_.outputs[index]);
    if (s.c != channels || s.h != in.h || s.w != in.w) {
      return absl::InvalidArgumentError(absl::StrCat("model output '", name, "' is ", s.c, " x ",
                                                     s.h, " x ", s.w, "; expected ", channels,
                                                     " x ", in.h, " x ", in.w));
    }
    return absl::OkStatus();
  };
  if (auto s = check_output(out.scores_output, "scores", static_cast<int>(d.classes.size()));
      !s.ok()) {
    return s;
  }
  if (d.has_orientation()) {
    if (auto s = check_output(out.sin_output, "sin", 1); !s.ok()) return s;
    if (auto s = check_output(out.cos_output, "cos", 1); !s.ok()) return s;
  } else {
    out.sin_output = out.cos_output = -1;
  }
  const int producer = graph_.values[graph_.outputs[out.scores_output]].producer;
  out.scores_are_probabilities = producer >= 0 && graph_.nodes[producer].op == OpType::kSoftmax;
  out.producer = model.producer_name();
  out.graph = std::move(graph_);
  return out;
}

}  // namespace

absl::StatusOr<ImportedModel> ImportOnnx(std::string_view bytes) {
  if (bytes.size() > kMaxModelBytes) {
    return absl::InvalidArgumentError(
        absl::StrCat("model file is ", bytes.size(), " bytes; the limit is ", kMaxModelBytes));
  }
  if (bytes.empty()) {
    // An empty file parses as an empty ModelProto, which then failed on its opset ("-1").
    return absl::InvalidArgumentError("model file is empty (0 bytes)");
  }
  onnx::ModelProto model;
  if (!model.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    return absl::InvalidArgumentError("model file is not a valid ONNX protobuf");
  }
  Importer importer;
  return importer.Run(model);
}

absl::StatusOr<ImportedModel> ImportOnnxFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open model file '", path, "'"));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  auto model = ImportOnnx(buffer.str());
  if (!model.ok()) {
    return absl::Status(model.status().code(), absl::StrCat(path, ": ", model.status().message()));
  }
  return model;
}

}  // namespace dog::engine
