#include "core/engine/graph.h"

#include <algorithm>
#include <utility>

#include "absl/strings/str_cat.h"

namespace dog::engine {
namespace {

absl::Status NodeError(const Node& n, const std::string& what) {
  return absl::InvalidArgumentError(absl::StrCat(OpTypeName(n.op), " node '", n.name, "': ", what));
}

bool SpatialOk(int v) { return v >= 1 && v <= kMaxSpatial; }

}  // namespace

const char* OpTypeName(OpType op) {
  switch (op) {
    case OpType::kConv:
      return "Conv";
    case OpType::kConvTranspose:
      return "ConvTranspose";
    case OpType::kMaxPool:
      return "MaxPool";
    case OpType::kRelu:
      return "Relu";
    case OpType::kSigmoid:
      return "Sigmoid";
    case OpType::kTanh:
      return "Tanh";
    case OpType::kAdd:
      return "Add";
    case OpType::kSlice:
      return "Slice";
    case OpType::kConcat:
      return "Concat";
    case OpType::kSoftmax:
      return "Softmax";
  }
  return "?";
}

int Graph::AddValue(std::string name) {
  values.push_back(Value{std::move(name), {}, -1});
  return static_cast<int>(values.size()) - 1;
}

int Graph::FindOutput(const std::string& name) const {
  for (std::size_t k = 0; k < output_names.size(); ++k) {
    if (output_names[k] == name) return static_cast<int>(k);
  }
  return -1;
}

absl::Status Graph::SortTopologically() {
  const int nv = static_cast<int>(values.size());
  if (input < 0 || input >= nv) return absl::InvalidArgumentError("graph has no input");
  std::vector<int> producer(nv, -1);
  for (int i = 0; i < static_cast<int>(nodes.size()); ++i) {
    const Node& n = nodes[i];
    if (n.output < 0 || n.output >= nv) return NodeError(n, "has no output");
    if (n.output == input || producer[n.output] != -1) {
      return NodeError(n, absl::StrCat("writes '", values[n.output].name,
                                       "', which another node or the input already defines"));
    }
    producer[n.output] = i;
    for (int in : n.inputs) {
      if (in < 0 || in >= nv) return NodeError(n, "has an undefined input");
    }
  }
  std::vector<bool> ready(nv, false), placed(nodes.size(), false);
  ready[input] = true;
  std::vector<Node> sorted;
  sorted.reserve(nodes.size());
  bool progress = true;
  while (sorted.size() < nodes.size() && progress) {
    progress = false;
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      if (placed[i]) continue;
      bool ok = true;
      for (int in : nodes[i].inputs) ok = ok && ready[in];
      if (!ok) continue;
      placed[i] = true;
      ready[nodes[i].output] = true;
      sorted.push_back(std::move(nodes[i]));
      progress = true;
    }
  }
  if (sorted.size() < nodes.size()) {
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      if (!placed[i]) {
        return NodeError(nodes[i], "depends on a value no node produces (or on a cycle)");
      }
    }
  }
  nodes = std::move(sorted);
  for (auto& v : values) v.producer = -1;
  for (int i = 0; i < static_cast<int>(nodes.size()); ++i) values[nodes[i].output].producer = i;
  for (int out : outputs) {
    if (out < 0 || out >= nv || values[out].producer < 0) {
      return absl::InvalidArgumentError("a graph output is produced by no node (or is the input)");
    }
  }
  return absl::OkStatus();
}

absl::Status Graph::InferShapes() {
  const Shape& in = values[input].shape;
  if (in.c < 1 || in.c > kMaxChannels || !SpatialOk(in.h) || !SpatialOk(in.w)) {
    return absl::InvalidArgumentError(
        absl::StrCat("graph input '", values[input].name, "' has shape ", in.c, "x", in.h, "x",
                     in.w, "; expected static positive C x H x W (H, W <= ", kMaxSpatial, ")"));
  }
  for (Node& n : nodes) {
    const std::size_t want_inputs = n.op == OpType::kAdd ? 2 : n.op == OpType::kConcat ? 0 : 1;
    if (want_inputs != 0 && n.inputs.size() != want_inputs) {
      return NodeError(
          n, absl::StrCat("has ", n.inputs.size(), " activation inputs; expected ", want_inputs));
    }
    if (n.inputs.empty()) return NodeError(n, "has no inputs");
    const Shape x = values[n.inputs[0]].shape;
    Shape y = x;
    switch (n.op) {
      case OpType::kConv:
      case OpType::kConvTranspose: {
        const bool conv = n.op == OpType::kConv;
        const int o = n.out_channels;
        for (int v : {n.kernel[0], n.kernel[1]}) {
          if (v < 1 || v > kMaxKernel) return NodeError(n, "kernel size out of range");
        }
        for (int v : {n.stride[0], n.stride[1], n.dilation[0], n.dilation[1]}) {
          if (v < 1 || v > kMaxKernel) return NodeError(n, "stride or dilation out of range");
        }
        for (int p : n.pads) {
          if (p < 0 || p > kMaxKernel * kMaxKernel) return NodeError(n, "pads out of range");
        }
        if (n.group < 1 || o < 1 || o > kMaxChannels || x.c % n.group != 0 || o % n.group != 0) {
          return NodeError(n, absl::StrCat("group ", n.group, " does not divide input channels ",
                                           x.c, " and output channels ", o));
        }
        const int64_t expect = static_cast<int64_t>(conv ? o : x.c) * ((conv ? x.c : o) / n.group) *
                               n.kernel[0] * n.kernel[1];
        if (static_cast<int64_t>(n.weights.size()) != expect) {
          return NodeError(n, absl::StrCat("has ", n.weights.size(), " weights; expected ", expect,
                                           " for input channels ", x.c));
        }
        if (!n.bias.empty() && static_cast<int>(n.bias.size()) != o) {
          return NodeError(n, absl::StrCat("bias has ", n.bias.size(), " values; expected ", o));
        }
        y.c = o;
        for (int a = 0; a < 2; ++a) {
          const int64_t xs = a == 0 ? x.h : x.w;
          const int64_t span = static_cast<int64_t>(n.dilation[a]) * (n.kernel[a] - 1) + 1;
          const int64_t pad = n.pads[a] + n.pads[a + 2];
          int64_t out;
          if (conv) {
            out = xs + pad < span ? 0 : (xs + pad - span) / n.stride[a] + 1;
          } else {
            if (n.output_padding[a] < 0 ||
                n.output_padding[a] >= std::max(n.stride[a], n.dilation[a])) {
              return NodeError(n, "output_padding must be smaller than stride or dilation");
            }
            out = (xs - 1) * n.stride[a] + span - pad + n.output_padding[a];
          }
          if (out < 1 || out > kMaxSpatial) {
            return NodeError(n, absl::StrCat("output size ", out, " along axis ", a + 2,
                                             " is out of range [1, ", kMaxSpatial, "]"));
          }
          (a == 0 ? y.h : y.w) = static_cast<int>(out);
        }
        break;
      }
      case OpType::kMaxPool:
        for (int a = 0; a < 2; ++a) {
          if (n.kernel[a] < 1 || n.kernel[a] > kMaxKernel || n.stride[a] < 1 ||
              n.stride[a] > kMaxKernel) {
            return NodeError(n, "kernel or stride out of range");
          }
          if (n.pads[a] < 0 || n.pads[a + 2] < 0 || n.pads[a] >= n.kernel[a] ||
              n.pads[a + 2] >= n.kernel[a]) {
            return NodeError(n, "every pad must be smaller than the kernel");
          }
          const int xs = a == 0 ? x.h : x.w;
          const int span = xs + n.pads[a] + n.pads[a + 2];
          if (span < n.kernel[a]) return NodeError(n, "kernel larger than the padded input");
          int out = (span - n.kernel[a]) / n.stride[a] + 1;
          if (n.ceil_mode) {
            out = (span - n.kernel[a] + n.stride[a] - 1) / n.stride[a] + 1;
            // ONNX/PyTorch rule: the last window must start inside the input or the left pad.
            if ((out - 1) * n.stride[a] >= xs + n.pads[a]) --out;
            n.pads[a + 2] += std::max(0, (out - 1) * n.stride[a] + n.kernel[a] - span);
          }
          (a == 0 ? y.h : y.w) = out;
        }
        n.ceil_mode = false;
        break;
      case OpType::kAdd:
        if (!(values[n.inputs[1]].shape == x)) {
          const Shape& b = values[n.inputs[1]].shape;
          return NodeError(n, absl::StrCat("adds shapes ", x.c, "x", x.h, "x", x.w, " and ", b.c,
                                           "x", b.h, "x", b.w, "; broadcasting is not supported"));
        }
        break;
      case OpType::kSlice: {
        const int64_t dims[3] = {x.c, x.h, x.w};
        int out[3];
        for (int a = 0; a < 3; ++a) {
          for (int64_t* v : {&n.begin[a], &n.end[a]}) {
            if (*v < 0) *v = std::max<int64_t>(*v, -dims[a]) + dims[a];
            *v = std::min(*v, dims[a]);
          }
          if (n.begin[a] >= n.end[a]) {
            return NodeError(n, absl::StrCat("slice [", n.begin[a], ", ", n.end[a], ") of axis ",
                                             a + 1, " is empty or outside [0, ", dims[a], ")"));
          }
          out[a] = static_cast<int>(n.end[a] - n.begin[a]);
        }
        y = Shape{out[0], out[1], out[2]};
        break;
      }
      case OpType::kConcat: {
        int64_t c = 0;
        for (int id : n.inputs) {
          const Shape& s = values[id].shape;
          if (s.h != x.h || s.w != x.w) return NodeError(n, "inputs differ in height or width");
          c += s.c;
        }
        if (c > kMaxChannels) return NodeError(n, "too many channels");
        y.c = static_cast<int>(c);
        break;
      }
      case OpType::kRelu:
      case OpType::kSigmoid:
      case OpType::kTanh:
      case OpType::kSoftmax:
        break;
    }
    if (y.elements() > kMaxElementsPerSample) return NodeError(n, "output too large");
    values[n.output].shape = y;
  }
  return absl::OkStatus();
}

void Graph::FuseActivations() {
  std::vector<int> uses(values.size(), 0);
  for (const Node& n : nodes) {
    for (int in : n.inputs) ++uses[in];
  }
  for (int out : outputs) ++uses[out];
  std::vector<bool> dead(nodes.size(), false);
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    Node& act = nodes[i];
    Activation a = act.op == OpType::kRelu      ? Activation::kRelu
                   : act.op == OpType::kSigmoid ? Activation::kSigmoid
                   : act.op == OpType::kTanh    ? Activation::kTanh
                                                : Activation::kNone;
    if (a == Activation::kNone) continue;
    const int p = values[act.inputs[0]].producer;
    if (p < 0 || uses[act.inputs[0]] != 1) continue;
    Node& conv = nodes[p];
    if ((conv.op != OpType::kConv && conv.op != OpType::kConvTranspose) ||
        conv.activation != Activation::kNone) {
      continue;
    }
    conv.activation = a;
    conv.output = act.output;
    dead[i] = true;
  }
  std::vector<Node> kept;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (!dead[i]) kept.push_back(std::move(nodes[i]));
  }
  nodes = std::move(kept);
  for (auto& v : values) v.producer = -1;
  for (int i = 0; i < static_cast<int>(nodes.size()); ++i) values[nodes[i].output].producer = i;
}

void Graph::MergeSlices() {
  std::vector<int> uses(values.size(), 0);
  for (const Node& n : nodes) {
    for (int in : n.inputs) ++uses[in];
  }
  for (int out : outputs) ++uses[out];
  for (Node& n : nodes) {
    if (n.op != OpType::kSlice) continue;
    const int p = values[n.inputs[0]].producer;
    if (p < 0 || nodes[p].op != OpType::kSlice || uses[n.inputs[0]] != 1) continue;
    const Node& first = nodes[p];
    for (int a = 0; a < 3; ++a) {
      n.end[a] = first.begin[a] + n.end[a];
      n.begin[a] = first.begin[a] + n.begin[a];
    }
    n.inputs[0] = first.inputs[0];  // `first` becomes dead and is removed below
  }
  RemoveDeadNodes();
}

void Graph::RemoveDeadNodes() {
  std::vector<bool> live_value(values.size(), false);
  for (int out : outputs) live_value[out] = true;
  std::vector<bool> live(nodes.size(), false);
  for (int i = static_cast<int>(nodes.size()) - 1; i >= 0; --i) {
    if (!live_value[nodes[i].output]) continue;
    live[i] = true;
    for (int in : nodes[i].inputs) live_value[in] = true;
  }
  std::vector<Node> kept;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (live[i]) kept.push_back(std::move(nodes[i]));
  }
  nodes = std::move(kept);
  for (auto& v : values) v.producer = -1;
  for (int i = 0; i < static_cast<int>(nodes.size()); ++i) values[nodes[i].output].producer = i;
}

absl::Status Graph::Finalize() {
  if (outputs.empty()) return absl::InvalidArgumentError("graph has no outputs");
  output_names.resize(outputs.size());
  if (absl::Status s = SortTopologically(); !s.ok()) return s;
  if (absl::Status s = InferShapes(); !s.ok()) return s;
  RemoveDeadNodes();
  FuseActivations();
  MergeSlices();
  return InferShapes();
}

int64_t Graph::MacsPerSample() const {
  int64_t macs = 0;
  for (const Node& n : nodes) {
    if (n.op == OpType::kConv) {
      macs += shape(n.output).elements() * static_cast<int64_t>(n.weights.size()) / n.out_channels;
    } else if (n.op == OpType::kConvTranspose) {
      macs += shape(n.inputs[0]).elements() * static_cast<int64_t>(n.weights.size()) /
              shape(n.inputs[0]).c;
    }
  }
  return macs;
}

}  // namespace dog::engine
