#include "core/engine/cpu/dnnl_plan.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/engine/cpu/host_kernels.h"

namespace dog::engine::cpu {
namespace {

using dnnl::memory;
using tag = dnnl::memory::format_tag;
using dt = dnnl::memory::data_type;

constexpr std::size_t kAlign = 64;
constexpr int kNarrowChannels = 16;

std::size_t AlignUp(std::size_t v) { return (v + kAlign - 1) / kAlign * kAlign; }

dnnl::algorithm EltwiseAlgorithm(Activation a) {
  switch (a) {
    case Activation::kRelu:
      return dnnl::algorithm::eltwise_relu;
    case Activation::kSigmoid:
      return dnnl::algorithm::eltwise_logistic;
    case Activation::kTanh:
      return dnnl::algorithm::eltwise_tanh;
    case Activation::kNone:
      break;
  }
  return dnnl::algorithm::undef;
}

// Assigns arena offsets by first fit over the steps' live ranges (a buffer lives from the step
// that first touches it to the last). Returns the arena size.
std::size_t PlanArena(const std::vector<memory::desc>& buffers, const std::vector<Step>& steps,
                      std::vector<std::size_t>& offsets) {
  const int n = static_cast<int>(buffers.size());
  std::vector<int> first(n, std::numeric_limits<int>::max()), last(n, -1);
  for (int s = 0; s < static_cast<int>(steps.size()); ++s) {
    for (const auto& [arg, ref] : steps[s].args) {
      if (ref.buffer < 0) continue;
      first[ref.buffer] = std::min(first[ref.buffer], s);
      last[ref.buffer] = std::max(last[ref.buffer], s);
    }
  }
  offsets.assign(n, 0);
  struct Live {
    std::size_t offset, size;
    int last;
  };
  std::vector<Live> live;
  std::size_t arena = 0;
  std::vector<int> order(n);
  for (int b = 0; b < n; ++b) order[b] = b;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return first[a] < first[b]; });
  for (int b : order) {
    if (last[b] < 0) continue;
    std::erase_if(live, [&](const Live& l) { return l.last < first[b]; });
    std::sort(live.begin(), live.end(),
              [](const Live& x, const Live& y) { return x.offset < y.offset; });
    const std::size_t size = AlignUp(std::max<std::size_t>(buffers[b].get_size(), 1));
    std::size_t at = 0;
    for (const Live& l : live) {
      if (at + size <= l.offset) break;
      at = std::max(at, l.offset + l.size);
    }
    offsets[b] = at;
    live.push_back({at, size, last[b]});
    arena = std::max(arena, at + size);
  }
  return arena;
}

HostKernel TwoClassSoftmaxStep(dnnl::memory::dim batch, dnnl::memory::dim cells) {
  return [batch, cells](const std::unordered_map<int, dnnl::memory>& args) {
    TwoClassSoftmax(static_cast<const float*>(args.at(DNNL_ARG_SRC).get_data_handle()),
                    static_cast<float*>(args.at(DNNL_ARG_DST).get_data_handle()), batch, cells);
  };
}

// oneDNN's GEMM + col2im path took 7-8 ms for the two-channel x32 upsampling of the FCN-32s
// heads on 2 cores.
struct NarrowDeconv {
  NarrowDeconvShape shape;
  Activation activation;
  std::vector<float> weights, bias;
};

HostKernel NarrowDeconvolutionStep(NarrowDeconv d) {
  return [d = std::move(d)](const std::unordered_map<int, dnnl::memory>& args) {
    NarrowDeconvolution(d.shape, d.weights, d.bias, d.activation,
                        static_cast<const float*>(args.at(DNNL_ARG_SRC).get_data_handle()),
                        static_cast<float*>(args.at(DNNL_ARG_DST).get_data_handle()));
  };
}

}  // namespace

const char* StepKindName(const Step& step) {
  if (step.host) return "host";
  using Kind = dnnl::primitive::kind;
  switch (step.primitive.get_kind()) {
    case Kind::convolution:
      return "convolution";
    case Kind::deconvolution:
      return "deconvolution";
    case Kind::pooling:
      return "pooling";
    case Kind::reorder:
      return "reorder";
    case Kind::binary:
      return "binary";
    case Kind::eltwise:
      return "eltwise";
    case Kind::softmax:
      return "softmax";
    case Kind::concat:
      return "concat";
    case Kind::sum:
      return "sum";
    default:
      return "other";
  }
}

void ExecuteStep(const Step& step, dnnl::stream& stream,
                 const std::unordered_map<int, dnnl::memory>& args) {
  if (step.host) {
    stream.wait();
    step.host(args);
    return;
  }
  step.primitive.execute(stream, args);
}

dnnl::memory WeightCache::Get(int node, const dnnl::memory& user, const memory::desc& md,
                              const dnnl::engine& engine, dnnl::stream& stream) {
  auto& entries = cache_[node];
  for (const auto& [have_md, mem] : entries) {
    if (have_md == md) return mem;
  }
  dnnl::memory out(md, engine);
  dnnl::reorder(user, out).execute(stream, const_cast<dnnl::memory&>(user), out);
  stream.wait();
  entries.emplace_back(md, out);
  return out;
}

class DnnlPlan::Builder {
 public:
  Builder(const Graph& g, Precision p, int batch, const dnnl::engine& eng, WeightCache& w,
          DnnlPlan& plan)
      : g_(g),
        batch_(batch),
        eng_(eng),
        stream_(eng),
        weights_(w),
        plan_(plan),
        dt_(p == Precision::kBf16 ? dt::bf16 : dt::f32) {
    attr_.set_scratchpad_mode(dnnl::scratchpad_mode::user);
  }

  // `at` names the node being built (for errors thrown by oneDNN).
  absl::Status Build(std::string* at) {
    value_buffer_.assign(g_.values.size(), -1);
    const Shape in = g_.shape(g_.input);
    plan_.user_input_md_ = memory::desc(Dims(in), dt::f32, tag::nchw);
    const int input_buffer = NewBuffer(memory::desc(Dims(in), dt_, tag::nchw));
    value_buffer_[g_.input] = input_buffer;
    AddReorder("input", BufferRef{kUserInput}, plan_.user_input_md_, input_buffer);
    for (std::size_t i = 0; i < g_.nodes.size(); ++i) {
      *at = absl::StrCat(OpTypeName(g_.nodes[i].op), " node '", g_.nodes[i].name, "'");
      if (absl::Status s = AddNode(static_cast<int>(i)); !s.ok()) return s;
    }
    *at = "outputs";
    for (std::size_t k = 0; k < g_.outputs.size(); ++k) {
      const int v = g_.outputs[k];
      memory::desc user(Dims(g_.shape(v)), dt::f32, tag::nchw);
      plan_.user_output_mds_.push_back(user);
      const int b = value_buffer_[v];
      AddReorderTo(absl::StrCat("output ", g_.output_names[k]), BufferRef{b}, plan_.buffers_[b],
                   UserOutput(static_cast<int>(k)), user);
    }
    plan_.arena_bytes_ = PlanArena(plan_.buffers_, plan_.steps_, plan_.offsets_);
    return absl::OkStatus();
  }

 private:
  memory::dims Dims(const Shape& s) const { return {batch_, s.c, s.h, s.w}; }
  memory::desc Any(const Shape& s, dt type) const { return memory::desc(Dims(s), type, tag::any); }
  dt DataTypeOf(int v) const { return plan_.buffers_[value_buffer_[v]].data_type(); }

  int NewBuffer(const memory::desc& md) {
    plan_.buffers_.push_back(md);
    return static_cast<int>(plan_.buffers_.size()) - 1;
  }

  void Track(const dnnl::primitive_desc_base& pd, Step& step) {
    step.impl = pd.impl_info_str();
    const std::size_t bytes = pd.scratchpad_desc().get_size();
    if (bytes > 0) {
      step.uses_scratchpad = true;
      plan_.scratchpad_bytes_ = std::max(plan_.scratchpad_bytes_, bytes);
    }
  }

  void AddReorderTo(std::string name, BufferRef from, const memory::desc& from_md, int to,
                    const memory::desc& to_md) {
    dnnl::reorder::primitive_desc pd(eng_, from_md, eng_, to_md, attr_);
    Step step;
    step.name = std::move(name);
    step.primitive = dnnl::reorder(pd);
    step.args = {{DNNL_ARG_FROM, from}, {DNNL_ARG_TO, BufferRef{to}}};
    Track(pd, step);
    plan_.steps_.push_back(std::move(step));
  }
  void AddReorder(std::string name, BufferRef from, const memory::desc& from_md, int to) {
    AddReorderTo(std::move(name), from, from_md, to, plan_.buffers_[to]);
  }

  // A buffer holding value v in layout `want`, reordering (once per layout) when needed.
  int Need(int v, const memory::desc& want) {
    const int b = value_buffer_[v];
    if (plan_.buffers_[b] == want) return b;
    for (const auto& [have, buf] : converted_[v]) {
      if (have == want) return buf;
    }
    const int nb = NewBuffer(want);
    AddReorder(absl::StrCat("reorder ", g_.values[v].name), BufferRef{b}, plan_.buffers_[b], nb);
    converted_[v].emplace_back(want, nb);
    return nb;
  }

  void Push(Step step, const dnnl::primitive_desc_base& pd) {
    Track(pd, step);
    plan_.steps_.push_back(std::move(step));
  }

  // A fresh attribute (dnnl::primitive_attr copies share one underlying object).
  dnnl::primitive_attr ActivationAttr(Activation a) const {
    dnnl::primitive_attr attr;
    attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);
    if (a != Activation::kNone) {
      dnnl::post_ops ops;
      ops.append_eltwise(1.0f, EltwiseAlgorithm(a), 0.0f, 0.0f);
      attr.set_post_ops(ops);
    }
    return attr;
  }

  std::pair<dnnl::memory, dnnl::memory> Weights(int index, const Node& n, bool transpose,
                                                const memory::desc& weights_md) {
    const int cin = g_.shape(n.inputs[0]).c;
    const int o = n.out_channels;
    memory::dims dims;
    tag t;
    if (n.group == 1) {
      dims = {o, cin, n.kernel[0], n.kernel[1]};
      t = transpose ? tag::iohw : tag::oihw;
    } else {
      dims = {n.group, o / n.group, cin / n.group, n.kernel[0], n.kernel[1]};
      t = transpose ? tag::giohw : tag::goihw;
    }
    dnnl::memory user(memory::desc(dims, dt::f32, t), eng_, const_cast<float*>(n.weights.data()));
    dnnl::memory w = weights_.Get(index, user, weights_md, eng_, stream_);
    dnnl::memory bias(memory::desc({o}, dt::f32, tag::x), eng_);
    float* b = static_cast<float*>(bias.get_data_handle());
    for (int k = 0; k < o; ++k) b[k] = n.bias.empty() ? 0.0f : n.bias[k];
    return {w, bias};
  }

  memory::dims WeightDims(const Node& n) const {
    const int cin = g_.shape(n.inputs[0]).c;
    if (n.group == 1) return {n.out_channels, cin, n.kernel[0], n.kernel[1]};
    return {n.group, n.out_channels / n.group, cin / n.group, n.kernel[0], n.kernel[1]};
  }

  absl::Status AddConv(int index, const Node& n) {
    const bool transpose = n.op == OpType::kConvTranspose;
    const Shape in = g_.shape(n.inputs[0]), out = g_.shape(n.output);
    // bf16 networks keep the narrow tail (score layers, deep-jet deconvolutions, crops, sums,
    // softmax: at most kNarrowChannels channels) in f32: it costs little and keeps the
    // probabilities within 1e-2 of an f32 run.
    const dt in_dt = DataTypeOf(n.inputs[0]);
    const dt out_dt = in_dt == dt::bf16 && n.out_channels > kNarrowChannels ? dt::bf16 : dt::f32;
    memory::desc w_any(WeightDims(n), in_dt, tag::any);
    memory::desc b_md({n.out_channels}, dt::f32, tag::x);
    const memory::dims strides = {n.stride[0], n.stride[1]};
    const memory::dims dil = {n.dilation[0] - 1, n.dilation[1] - 1};
    const memory::dims pad_l = {n.pads[0], n.pads[1]};
    memory::dims pad_r = {n.pads[2], n.pads[3]};
    dnnl::primitive_attr attr = ActivationAttr(n.activation);
    Step step;
    step.name = n.name;
    if (transpose && n.group == 1 && n.dilation[0] == 1 && n.dilation[1] == 1 &&
        in.c <= kNarrowChannels && n.out_channels <= kNarrowChannels && in_dt == dt::f32) {
      NarrowDeconv d{{batch_, in.c, in.h, in.w, n.out_channels, out.h, out.w, n.kernel[0],
                      n.kernel[1], n.stride[0], n.stride[1], n.pads[0], n.pads[1]},
                     n.activation,
                     n.weights,
                     std::vector<float>(n.out_channels, 0.0f)};
      for (int k = 0; k < n.out_channels && !n.bias.empty(); ++k) d.bias[k] = n.bias[k];
      const memory::desc src_nchw(Dims(in), dt::f32, tag::nchw);
      const int src = Need(n.inputs[0], src_nchw);
      const int dst = NewBuffer(memory::desc(Dims(out), dt::f32, tag::nchw));
      value_buffer_[n.output] = dst;
      step.host = NarrowDeconvolutionStep(std::move(d));
      step.impl = "narrow deconvolution (dogserve)";
      step.args = {{DNNL_ARG_SRC, BufferRef{src}}, {DNNL_ARG_DST, BufferRef{dst}}};
      plan_.steps_.push_back(std::move(step));
      return absl::OkStatus();
    }
    memory::desc src_md, w_md, dst_md;
    dnnl::primitive_desc_base pd_base;
    if (!transpose) {
      dnnl::convolution_forward::desc d(dnnl::prop_kind::forward_inference,
                                        dnnl::algorithm::convolution_direct, Any(in, in_dt), w_any,
                                        b_md, Any(out, out_dt), strides, dil, pad_l, pad_r);
      dnnl::convolution_forward::primitive_desc pd(d, attr, eng_);
      src_md = pd.src_desc();
      w_md = pd.weights_desc();
      dst_md = pd.dst_desc();
      step.primitive = dnnl::convolution_forward(pd);
      pd_base = pd;
    } else {
      pad_r = {n.pads[2] - n.output_padding[0], n.pads[3] - n.output_padding[1]};
      if (pad_r[0] < 0 || pad_r[1] < 0) {
        return absl::UnimplementedError(absl::StrCat("ConvTranspose node '", n.name,
                                                     "': output_padding larger than the end pads"));
      }
      dnnl::deconvolution_forward::desc d(
          dnnl::prop_kind::forward_inference, dnnl::algorithm::deconvolution_direct, Any(in, in_dt),
          w_any, b_md, Any(out, out_dt), strides, dil, pad_l, pad_r);
      dnnl::deconvolution_forward::primitive_desc pd(d, attr, eng_);
      src_md = pd.src_desc();
      w_md = pd.weights_desc();
      dst_md = pd.dst_desc();
      step.primitive = dnnl::deconvolution_forward(pd);
      pd_base = pd;
    }
    auto [w, b] = Weights(index, n, transpose, w_md);
    const int src = Need(n.inputs[0], src_md);
    const int dst = NewBuffer(dst_md);
    value_buffer_[n.output] = dst;
    step.args = {{DNNL_ARG_SRC, BufferRef{src}}, {DNNL_ARG_DST, BufferRef{dst}}};
    step.constants = {{DNNL_ARG_WEIGHTS, w}, {DNNL_ARG_BIAS, b}};
    Push(std::move(step), pd_base);
    return absl::OkStatus();
  }

  // The same layout family as `md` for other dims (for crops), else plain nchw.
  memory::desc SameLayout(const memory::desc& md, const Shape& from, const Shape& to) const {
    const dt type = md.data_type();
    for (tag t : {tag::nchw, tag::nhwc, tag::nChw16c, tag::nChw8c, tag::nChw4c}) {
      if (memory::desc(Dims(from), type, t) == md) return memory::desc(Dims(to), type, t);
    }
    return memory::desc(Dims(to), type, tag::nchw);
  }

  absl::Status AddNode(int index) {
    const Node& n = g_.nodes[index];
    const Shape out = g_.shape(n.output);
    const int in0 = n.inputs[0];
    const memory::desc in_md = plan_.buffers_[value_buffer_[in0]];  // a copy: buffers_ grows
    Step step;
    step.name = n.name;
    switch (n.op) {
      case OpType::kConv:
      case OpType::kConvTranspose:
        return AddConv(index, n);
      case OpType::kMaxPool: {
        dnnl::pooling_forward::desc d(
            dnnl::prop_kind::forward_inference, dnnl::algorithm::pooling_max, in_md,
            Any(out, in_md.data_type()), {n.stride[0], n.stride[1]}, {n.kernel[0], n.kernel[1]},
            {n.pads[0], n.pads[1]}, {n.pads[2], n.pads[3]});
        dnnl::pooling_forward::primitive_desc pd(d, attr_, eng_);
        const int dst = NewBuffer(pd.dst_desc());
        step.primitive = dnnl::pooling_forward(pd);
        step.args = {{DNNL_ARG_SRC, BufferRef{Need(in0, pd.src_desc())}},
                     {DNNL_ARG_DST, BufferRef{dst}}};
        value_buffer_[n.output] = dst;
        Push(std::move(step), pd);
        return absl::OkStatus();
      }
      case OpType::kRelu:
      case OpType::kSigmoid:
      case OpType::kTanh: {
        const Activation a = n.op == OpType::kRelu      ? Activation::kRelu
                             : n.op == OpType::kSigmoid ? Activation::kSigmoid
                                                        : Activation::kTanh;
        dnnl::eltwise_forward::desc d(dnnl::prop_kind::forward_inference, EltwiseAlgorithm(a),
                                      in_md, 0.0f, 0.0f);
        dnnl::eltwise_forward::primitive_desc pd(d, attr_, eng_);
        const int dst = NewBuffer(pd.dst_desc());
        step.primitive = dnnl::eltwise_forward(pd);
        step.args = {{DNNL_ARG_SRC, BufferRef{value_buffer_[in0]}}, {DNNL_ARG_DST, BufferRef{dst}}};
        value_buffer_[n.output] = dst;
        Push(std::move(step), pd);
        return absl::OkStatus();
      }
      case OpType::kAdd: {
        const memory::desc md = in_md;
        const int a = value_buffer_[in0];
        const int b = Need(n.inputs[1], md);
        dnnl::binary::desc d(dnnl::algorithm::binary_add, md, md, md);
        dnnl::binary::primitive_desc pd(d, attr_, eng_);
        const int dst = NewBuffer(pd.dst_desc());
        step.primitive = dnnl::binary(pd);
        step.args = {{DNNL_ARG_SRC_0, BufferRef{a}},
                     {DNNL_ARG_SRC_1, BufferRef{b}},
                     {DNNL_ARG_DST, BufferRef{dst}}};
        value_buffer_[n.output] = dst;
        Push(std::move(step), pd);
        return absl::OkStatus();
      }
      case OpType::kSlice: {
        const Shape in = g_.shape(in0);
        int src = value_buffer_[in0];
        memory::desc src_md = in_md;
        if (n.begin[0] != 0 || n.end[0] != in.c) {  // channel crop: blocks must not be split
          src_md = memory::desc(Dims(in), in_md.data_type(), tag::nchw);
          src = Need(in0, src_md);
        }
        memory::desc sub =
            src_md.submemory_desc(Dims(out), {0, n.begin[0], n.begin[1], n.begin[2]});
        const memory::desc dst_md = SameLayout(src_md, in, out);
        const int dst = NewBuffer(dst_md);
        value_buffer_[n.output] = dst;
        AddReorder(n.name, BufferRef{src, true, sub}, sub, dst);
        return absl::OkStatus();
      }
      case OpType::kConcat: {
        std::vector<memory::desc> srcs;
        std::vector<int> src_buffers;
        for (int v : n.inputs) {
          int b = value_buffer_[v];
          if (plan_.buffers_[b].data_type() != in_md.data_type()) {  // one type for concat
            b = Need(v, memory::desc(Dims(g_.shape(v)), in_md.data_type(), tag::nchw));
          }
          src_buffers.push_back(b);
          srcs.push_back(plan_.buffers_[b]);
        }
        dnnl::concat::primitive_desc pd(1, srcs, eng_, attr_);
        const int dst = NewBuffer(pd.dst_desc());
        step.primitive = dnnl::concat(pd);
        for (std::size_t k = 0; k < n.inputs.size(); ++k) {
          step.args.push_back(
              {DNNL_ARG_MULTIPLE_SRC + static_cast<int>(k), BufferRef{src_buffers[k]}});
        }
        step.args.push_back({DNNL_ARG_DST, BufferRef{dst}});
        value_buffer_[n.output] = dst;
        Push(std::move(step), pd);
        return absl::OkStatus();
      }
      case OpType::kSoftmax: {
        if (in_md.dims()[1] == 2 && in_md.data_type() == dt::f32) {
          // Two classes (the FCNs' dynamic/static head): one exp per cell on planar f32, 4-7x
          // faster than oneDNN's softmax, whose kernels are built for wide channel axes.
          const memory::desc nchw(in_md.dims(), dt::f32, tag::nchw);
          const int dst = NewBuffer(nchw);
          step.host = TwoClassSoftmaxStep(in_md.dims()[0], in_md.dims()[2] * in_md.dims()[3]);
          step.impl = "two-class softmax (dogserve)";
          step.args = {{DNNL_ARG_SRC, BufferRef{Need(in0, nchw)}}, {DNNL_ARG_DST, BufferRef{dst}}};
          value_buffer_[n.output] = dst;
          plan_.steps_.push_back(std::move(step));
          return absl::OkStatus();
        }
        // Over the channels, in nhwc: oneDNN's vectorised softmax needs the axis dense. Over
        // nchw or a blocked layout it falls back to its reference code, which took 53 of the
        // 68 ms of a half-width Alex-32s frame (2 x 608 x 608) on 2 cores.
        const memory::desc nhwc(in_md.dims(), in_md.data_type(), tag::nhwc);
        dnnl::softmax_forward::desc d(dnnl::prop_kind::forward_inference, nhwc, 1);
        dnnl::softmax_forward::primitive_desc pd(d, attr_, eng_);
        const int dst = NewBuffer(pd.dst_desc());
        step.primitive = dnnl::softmax_forward(pd);
        step.args = {{DNNL_ARG_SRC, BufferRef{Need(in0, nhwc)}}, {DNNL_ARG_DST, BufferRef{dst}}};
        value_buffer_[n.output] = dst;
        Push(std::move(step), pd);
        return absl::OkStatus();
      }
    }
    return absl::InternalError("unhandled op");
  }

  const Graph& g_;
  const int batch_;
  const dnnl::engine& eng_;
  dnnl::stream stream_;
  WeightCache& weights_;
  DnnlPlan& plan_;
  const dt dt_;
  dnnl::primitive_attr attr_;
  std::vector<int> value_buffer_;
  std::map<int, std::vector<std::pair<memory::desc, int>>> converted_;
};

absl::StatusOr<std::unique_ptr<DnnlPlan>> DnnlPlan::Build(const Graph& graph, Precision precision,
                                                          int batch, const dnnl::engine& engine,
                                                          WeightCache& weights) {
  auto plan = std::make_unique<DnnlPlan>();
  plan->batch_ = batch;
  std::string at = "input";
  try {
    Builder builder(graph, precision, batch, engine, weights, *plan);
    if (absl::Status s = builder.Build(&at); !s.ok()) return s;
  } catch (const dnnl::error& e) {
    return absl::InternalError(absl::StrCat("oneDNN could not build the ", PrecisionName(precision),
                                            " network for batch ", batch, " at '", at,
                                            "': ", e.what()));
  }
  return plan;
}

}  // namespace dog::engine::cpu
