#include "core/engine/cuda/cuda_session.h"

#include <algorithm>
#include <cstring>
#include <map>
#include <optional>
#include <utility>

#include "absl/strings/str_cat.h"
#include "core/engine/cuda/cuda_check.h"
#include "core/engine/frame_path.h"

namespace dog::engine::cuda {
namespace {

constexpr std::size_t kFindWorkspaceBytes = std::size_t{512} << 20;
constexpr std::size_t kThresholdBytes = 4 * sizeof(float);

int ActivationCode(Activation a) {
  switch (a) {
    case Activation::kNone:
      return 0;
    case Activation::kRelu:
      return 1;
    case Activation::kSigmoid:
      return 2;
    case Activation::kTanh:
      return 3;
  }
  return 0;
}

absl::Status SetTensor(TensorDesc& d, cudnnDataType_t t, const ActShape& s) {
  DOG_CUDNN_RETURN_IF_ERROR(cudnnCreateTensorDescriptor(d.out()));
  DOG_CUDNN_RETURN_IF_ERROR(
      cudnnSetTensor4dDescriptor(d.get(), CUDNN_TENSOR_NHWC, t, s.n, s.cp, s.h, s.w));
  return absl::OkStatus();
}

}  // namespace

ActShape CudaSession::Act(int value, int batch) const {
  const Shape& s = model_.graph().shape(value);
  return ActShape{batch, s.h, s.w, s.c, model_.Padded(s.c)};
}

std::size_t CudaSession::FrameInputBytes(int batch) const {
  const auto& d = model_.info().description;
  return kThresholdBytes + static_cast<std::size_t>(batch) * 7 * d.rows * d.cols * sizeof(float);
}

std::size_t CudaSession::FrameOutputBytes(int batch) const {
  const auto& d = model_.info().description;
  return static_cast<std::size_t>(batch) * d.rows * d.cols * (2 * sizeof(float) + 1);
}

namespace {

// Appends every successful algorithm of a cudnnFind*AlgorithmEx result, skipping tensor-core
// algorithms for exact fp32.
template <typename Perf>
void CollectAlgorithms(const Perf* perf, int returned, Precision precision,
                       std::vector<std::pair<int, double>>& out) {
  for (int k = 0; k < returned; ++k) {
    if (perf[k].status != CUDNN_STATUS_SUCCESS || perf[k].time < 0) continue;
    if (precision == Precision::kFp32 && perf[k].mathType == CUDNN_TENSOR_OP_MATH) continue;
    out.emplace_back(static_cast<int>(perf[k].algo), static_cast<double>(perf[k].time));
  }
}

}  // namespace

absl::Status CudaSession::DescribeConv(std::size_t i, int batch, ConvPlan& c) {
  const Node& n = model_.graph().nodes[i];
  const cudnnDataType_t dt = model_.type() == DevType::kF16 ? CUDNN_DATA_HALF : CUDNN_DATA_FLOAT;
  const cudnnMathType_t math =
      model_.info().precision == Precision::kFp32 ? CUDNN_FMA_MATH : CUDNN_TENSOR_OP_MATH;
  const bool conv = n.op == OpType::kConv;
  const ActShape xs = Act(n.inputs[0], batch), ys = Act(n.output, batch);
  DOG_RETURN_IF_ERROR(SetTensor(c.x, dt, xs));
  DOG_RETURN_IF_ERROR(SetTensor(c.y, dt, ys));
  DOG_RETURN_IF_ERROR(SetTensor(c.bias, dt, ActShape{1, 1, 1, ys.c, ys.cp}));
  DOG_CUDNN_RETURN_IF_ERROR(cudnnCreateFilterDescriptor(c.w.out()));
  // Conv filter K = out channels, C = in; backward-data filter K = dy (deconv input) channels.
  DOG_CUDNN_RETURN_IF_ERROR(cudnnSetFilter4dDescriptor(c.w.get(), dt, CUDNN_TENSOR_NHWC,
                                                       conv ? ys.cp : xs.cp, conv ? xs.cp : ys.cp,
                                                       n.kernel[0], n.kernel[1]));
  DOG_CUDNN_RETURN_IF_ERROR(cudnnCreateConvolutionDescriptor(c.conv.out()));
  DOG_CUDNN_RETURN_IF_ERROR(cudnnSetConvolution2dDescriptor(
      c.conv.get(), n.pads[0], n.pads[1], n.stride[0], n.stride[1], n.dilation[0], n.dilation[1],
      CUDNN_CROSS_CORRELATION, CUDNN_DATA_FLOAT));
  DOG_CUDNN_RETURN_IF_ERROR(cudnnSetConvolutionMathType(c.conv.get(), math));
  if (conv && n.activation == Activation::kRelu) {
    DOG_CUDNN_RETURN_IF_ERROR(cudnnCreateActivationDescriptor(c.relu.out()));
    DOG_CUDNN_RETURN_IF_ERROR(cudnnSetActivationDescriptor(c.relu.get(), CUDNN_ACTIVATION_RELU,
                                                           CUDNN_NOT_PROPAGATE_NAN, 0.0));
  }
  return absl::OkStatus();
}

absl::Status CudaSession::FindAlgorithms(std::size_t i, const ConvPlan& c, void* find_ws,
                                         std::size_t find_bytes,
                                         std::vector<std::pair<int, double>>& out) {
  const Node& n = model_.graph().nodes[i];
  const Precision precision = model_.info().precision;
  void* x = values_[n.inputs[0]].get();
  void* y = values_[n.output].get();
  const void* w = model_.weights(static_cast<int>(i)).filter.get();
  int returned = 0;
  out.clear();
  if (n.op == OpType::kConv) {
    cudnnConvolutionFwdAlgoPerf_t perf[CUDNN_CONVOLUTION_FWD_ALGO_COUNT];
    DOG_CUDNN_RETURN_IF_ERROR(cudnnFindConvolutionForwardAlgorithmEx(
        cudnn_.get(), c.x.get(), x, c.w.get(), w, c.conv.get(), c.y.get(), y,
        CUDNN_CONVOLUTION_FWD_ALGO_COUNT, &returned, perf, find_ws, find_bytes));
    CollectAlgorithms(perf, returned, precision, out);
  } else {
    cudnnConvolutionBwdDataAlgoPerf_t perf[CUDNN_CONVOLUTION_BWD_DATA_ALGO_COUNT];
    DOG_CUDNN_RETURN_IF_ERROR(cudnnFindConvolutionBackwardDataAlgorithmEx(
        cudnn_.get(), c.w.get(), w, c.x.get(), x, c.conv.get(), c.y.get(), y,
        CUDNN_CONVOLUTION_BWD_DATA_ALGO_COUNT, &returned, perf, find_ws, find_bytes));
    CollectAlgorithms(perf, returned, precision, out);
  }
  return absl::OkStatus();
}

absl::StatusOr<std::size_t> CudaSession::WorkspaceFor(std::size_t i, const ConvPlan& c) {
  std::size_t bytes = 0;
  if (c.narrow) return bytes;
  if (model_.graph().nodes[i].op == OpType::kConv) {
    DOG_CUDNN_RETURN_IF_ERROR(cudnnGetConvolutionForwardWorkspaceSize(
        cudnn_.get(), c.x.get(), c.w.get(), c.conv.get(), c.y.get(),
        static_cast<cudnnConvolutionFwdAlgo_t>(c.algo), &bytes));
  } else {
    DOG_CUDNN_RETURN_IF_ERROR(cudnnGetConvolutionBackwardDataWorkspaceSize(
        cudnn_.get(), c.w.get(), c.x.get(), c.conv.get(), c.y.get(),
        static_cast<cudnnConvolutionBwdDataAlgo_t>(c.algo), &bytes));
  }
  return bytes;
}

absl::Status CudaSession::PlanConvs(void* find_ws, std::size_t find_bytes) {
  const Graph& g = model_.graph();
  const int max_batch = model_.info().max_batch;
  plans_.resize(max_batch);
  for (BatchPlan& plan : plans_) plan.convs.resize(g.nodes.size());
  // The batch sizes whose per-frame times decide: the smallest (latency) and the largest
  // (throughput). One decision per node holds for every batch size, so that a frame's answer
  // does not depend on how many frames shared its batch.
  std::vector<int> probes = {1};
  if (max_batch > 1) probes.push_back(max_batch);
  for (std::size_t i = 0; i < g.nodes.size(); ++i) {
    const Node& n = g.nodes[i];
    if (n.op != OpType::kConv && n.op != OpType::kConvTranspose) continue;
    for (int b = 1; b <= max_batch; ++b)
      DOG_RETURN_IF_ERROR(DescribeConv(i, b, plans_[b - 1].convs[i]));
    // Algorithm: found by cuDNN at each probe, scored by the sum of its per-frame times.
    std::map<int, std::pair<double, std::size_t>> scores;  // algo -> (score, probes found at)
    std::vector<std::pair<int, double>> found;
    for (int b : probes) {
      DOG_RETURN_IF_ERROR(FindAlgorithms(i, plans_[b - 1].convs[i], find_ws, find_bytes, found));
      for (const auto& [algo, ms] : found) {
        scores[algo].first += ms / b;
        ++scores[algo].second;
      }
    }
    ConvChoice choice;
    double best = 0;
    for (const auto& [algo, score] : scores) {
      if (score.second != probes.size()) continue;
      if (choice.algo < 0 || score.first < best) {
        choice.algo = algo;
        best = score.first;
      }
    }
    if (choice.algo < 0 && !NarrowFits(i, 1)) {
      return absl::UnimplementedError(
          absl::StrCat("cuDNN has no algorithm for ", OpTypeName(n.op), " node '", n.name, "'"));
    }
    DOG_RETURN_IF_ERROR(ChooseConvPath(i, probes, find_ws, find_bytes, choice));
    for (int b = 1; b <= max_batch; ++b) {
      ConvPlan& c = plans_[b - 1].convs[i];
      c.algo = choice.algo;
      c.fused = choice.fused;
      c.narrow = choice.narrow;
      absl::StatusOr<std::size_t> bytes = WorkspaceFor(i, c);
      if (!bytes.ok()) {
        return absl::InternalError(
            absl::StrCat("cuDNN algorithm ", c.algo, " of ", OpTypeName(n.op), " node '", n.name,
                         "' fails at batch ", b, ": ", bytes.status().message()));
      }
      workspace_bytes_ = std::max(workspace_bytes_, *bytes);
    }
  }
  return absl::OkStatus();
}

absl::Status CudaSession::EnqueueConv(std::size_t i, int batch, const ConvPlan& c, void* workspace,
                                      std::size_t workspace_bytes) {
  const Node& n = model_.graph().nodes[i];
  const DevType t = model_.type();
  cudaStream_t st = stream_.get();
  const float one = 1.0f, zero = 0.0f;
  const ActShape xs = Act(n.inputs[0], batch), ys = Act(n.output, batch);
  const void* x = values_[n.inputs[0]].get();
  void* y = values_[n.output].get();
  const PackedWeights& w = model_.weights(static_cast<int>(i));
  if (c.narrow) {
    DOG_CUDA_RETURN_IF_ERROR(LaunchNarrowDeconv(
        t, x, xs, w.filter.get(), w.bias.get(), y, ys, n.kernel[0], n.kernel[1], n.stride[0],
        n.stride[1], n.pads[0], n.pads[1], ActivationCode(n.activation), st));
    return absl::OkStatus();
  }
  if (c.fused) {
    DOG_CUDNN_RETURN_IF_ERROR(cudnnConvolutionBiasActivationForward(
        cudnn_.get(), &one, c.x.get(), x, c.w.get(), w.filter.get(), c.conv.get(),
        static_cast<cudnnConvolutionFwdAlgo_t>(c.algo), workspace, workspace_bytes, &zero,
        c.y.get(), y, c.bias.get(), w.bias.get(), c.relu.get(), c.y.get(), y));
    return absl::OkStatus();
  }
  if (n.op == OpType::kConv) {
    DOG_CUDNN_RETURN_IF_ERROR(
        cudnnConvolutionForward(cudnn_.get(), &one, c.x.get(), x, c.w.get(), w.filter.get(),
                                c.conv.get(), static_cast<cudnnConvolutionFwdAlgo_t>(c.algo),
                                workspace, workspace_bytes, &zero, c.y.get(), y));
  } else {
    DOG_CUDNN_RETURN_IF_ERROR(cudnnConvolutionBackwardData(
        cudnn_.get(), &one, c.w.get(), w.filter.get(), c.x.get(), x, c.conv.get(),
        static_cast<cudnnConvolutionBwdDataAlgo_t>(c.algo), workspace, workspace_bytes, &zero,
        c.y.get(), y));
  }
  DOG_CUDA_RETURN_IF_ERROR(
      LaunchBiasActivation(t, y, w.bias.get(), ys, ActivationCode(n.activation), st));
  return absl::OkStatus();
}

bool CudaSession::NarrowFits(std::size_t i, int batch) const {
  const Node& n = model_.graph().nodes[i];
  return n.op == OpType::kConvTranspose && n.dilation[0] == 1 && n.dilation[1] == 1 &&
         Act(n.inputs[0], batch).c <= kMaxNarrowChannels &&
         Act(n.output, batch).cp <= kMaxNarrowChannels;
}

absl::Status CudaSession::ChooseConvPath(std::size_t i, const std::vector<int>& probes,
                                         void* find_ws, std::size_t find_bytes,
                                         ConvChoice& choice) {
  const Node& n = model_.graph().nodes[i];
  // Per-frame device time of one path summed over the probe batch sizes; nullopt when the path
  // cannot run (cuDNN refuses the fused call for this algorithm, say).
  auto score = [&](const ConvChoice& path) -> std::optional<double> {
    double total = 0;
    for (int b : probes) {
      ConvPlan& c = plans_[b - 1].convs[i];
      c.algo = path.algo;
      c.fused = path.fused;
      c.narrow = path.narrow;
      double ms = 0;
      const absl::Status timed =
          TimeRepeated([&] { return EnqueueConv(i, b, c, find_ws, find_bytes); }, 3, &ms);
      if (!timed.ok()) {
        (void)cudaGetLastError();  // a refused launch leaves no sticky error; clear the last one
        return std::nullopt;
      }
      total += ms / b;
    }
    return total;
  };
  std::vector<ConvChoice> candidates;
  if (choice.algo >= 0) {
    // cuDNN may run its fused call as three kernels; our bias + activation pass may win.
    if (n.op == OpType::kConv && n.activation == Activation::kRelu) {
      candidates.push_back({choice.algo, /*fused=*/true, false});
    }
    candidates.push_back({choice.algo, false, false});
  }
  if (NarrowFits(i, 1)) candidates.push_back({-1, false, /*narrow=*/true});
  std::optional<double> best;
  for (const ConvChoice& path : candidates) {
    const std::optional<double> t = score(path);
    if (t.has_value() && (!best.has_value() || *t < *best)) {
      best = t;
      choice = path;
    }
  }
  if (!best.has_value()) {
    return absl::UnimplementedError(
        absl::StrCat("no way to run ", OpTypeName(n.op), " node '", n.name, "' on this device"));
  }
  return absl::OkStatus();
}

absl::Status CudaSession::EnqueueNode(std::size_t i, int batch, const BatchPlan& plan) {
  const Graph& g = model_.graph();
  const DevType t = model_.type();
  cudaStream_t st = stream_.get();
  const Node& n = g.nodes[i];
  const ActShape ys = Act(n.output, batch);
  void* y = values_[n.output].get();
  const void* x = values_[n.inputs[0]].get();
  const ActShape xs = Act(n.inputs[0], batch);
  switch (n.op) {
    case OpType::kConv:
    case OpType::kConvTranspose:
      DOG_RETURN_IF_ERROR(EnqueueConv(i, batch, plan.convs[i], workspace_.get(), workspace_bytes_));
      break;
    case OpType::kMaxPool:
      DOG_CUDA_RETURN_IF_ERROR(LaunchMaxPool(t, x, xs, y, ys, n.kernel[0], n.kernel[1], n.stride[0],
                                             n.stride[1], n.pads[0], n.pads[1], st));
      break;
    case OpType::kRelu:
    case OpType::kSigmoid:
    case OpType::kTanh: {
      const int code = n.op == OpType::kRelu ? 1 : n.op == OpType::kSigmoid ? 2 : 3;
      DOG_CUDA_RETURN_IF_ERROR(cudaMemcpyAsync(y, x, ys.elements() * model_.element_bytes(),
                                               cudaMemcpyDeviceToDevice, st));
      DOG_CUDA_RETURN_IF_ERROR(LaunchBiasActivation(t, y, nullptr, ys, code, st));
      break;
    }
    case OpType::kAdd:
      DOG_CUDA_RETURN_IF_ERROR(LaunchAdd(t, x, values_[n.inputs[1]].get(), y, ys.elements(), st));
      break;
    case OpType::kSlice:
      DOG_CUDA_RETURN_IF_ERROR(LaunchSlice(t, x, xs, y, ys, static_cast<int>(n.begin[0]),
                                           static_cast<int>(n.begin[1]),
                                           static_cast<int>(n.begin[2]), st));
      break;
    case OpType::kConcat: {
      int offset = 0;
      for (int in : n.inputs) {
        const ActShape s = Act(in, batch);
        DOG_CUDA_RETURN_IF_ERROR(LaunchConcatCopy(t, values_[in].get(), s, y, ys, offset, st));
        offset += s.c;
      }
      break;
    }
    case OpType::kSoftmax:
      DOG_CUDA_RETURN_IF_ERROR(LaunchSoftmax(t, x, y, ys, st));
      break;
  }
  return absl::OkStatus();
}

absl::Status CudaSession::EnqueueNetwork(int batch, const BatchPlan& plan) {
  for (std::size_t i = 0; i < model_.graph().nodes.size(); ++i) {
    DOG_RETURN_IF_ERROR(EnqueueNode(i, batch, plan));
  }
  return absl::OkStatus();
}

absl::Status CudaSession::EnqueueEngine(int batch, const BatchPlan& plan) {
  const Graph& g = model_.graph();
  const int in = g.input;
  DOG_CUDA_RETURN_IF_ERROR(LaunchNchwToNhwc(model_.type(),
                                            static_cast<const float*>(engine_in_.get()),
                                            values_[in].get(), Act(in, batch), stream_.get()));
  DOG_RETURN_IF_ERROR(EnqueueNetwork(batch, plan));
  for (std::size_t k = 0; k < g.outputs.size(); ++k) {
    DOG_CUDA_RETURN_IF_ERROR(LaunchNhwcToNchw(model_.type(), values_[g.outputs[k]].get(),
                                              static_cast<float*>(engine_out_[k].get()),
                                              Act(g.outputs[k], batch), stream_.get()));
  }
  return absl::OkStatus();
}

absl::Status CudaSession::EnqueueFrame(int batch, const BatchPlan& plan) {
  const Graph& g = model_.graph();
  const ModelInfo& info = model_.info();
  const ModelDescription& d = info.description;
  const std::size_t cells = static_cast<std::size_t>(d.rows) * d.cols;
  auto* base = static_cast<unsigned char*>(frame_in_.get());
  const float* thresholds = reinterpret_cast<const float*>(base);
  const float* planes = reinterpret_cast<const float*>(base + kThresholdBytes);
  EncodeParams ep;
  ep.combination = d.encoding.combination;
  ep.range_t = d.encoding.range_t;
  ep.discretize = d.encoding.discretize_8bit;
  const auto pad = PaddingValue(d.encoding);
  std::copy(pad.begin(), pad.end(), ep.pad);
  DOG_CUDA_RETURN_IF_ERROR(LaunchEncode(model_.type(), planes, d.rows, d.cols, ep,
                                        values_[g.input].get(), Act(g.input, batch),
                                        stream_.get()));
  DOG_RETURN_IF_ERROR(EnqueueNetwork(batch, plan));
  PostprocessArgs a;
  const int scores = g.outputs[info.scores_output];
  a.scores = values_[scores].get();
  a.scores_shape = Act(scores, batch);
  a.scores_are_probabilities = info.scores_are_probabilities;
  a.dynamic_class = d.dynamic_class;
  a.planes = planes;
  a.rows = d.rows;
  a.cols = d.cols;
  a.thresholds = thresholds;
  auto* out = static_cast<unsigned char*>(frame_out_.get());
  a.probability = reinterpret_cast<float*>(out);
  a.angle = reinterpret_cast<float*>(out + batch * cells * sizeof(float));
  a.labels = out + 2 * batch * cells * sizeof(float);
  if (info.sin_output >= 0 && info.cos_output >= 0) {
    a.sin = values_[g.outputs[info.sin_output]].get();
    a.cos = values_[g.outputs[info.cos_output]].get();
    a.head_shape = Act(g.outputs[info.sin_output], batch);
  } else {
    a.angle = nullptr;
  }
  DOG_CUDA_RETURN_IF_ERROR(LaunchPostprocess(model_.type(), a, stream_.get()));
  return absl::OkStatus();
}

absl::Status CudaSession::Capture(const std::function<absl::Status()>& enqueue, GraphExec& exec) {
  // One eager pass first: lazy module loading and cuDNN's first-call setup stay out of capture.
  DOG_RETURN_IF_ERROR(enqueue());
  DOG_CUDA_RETURN_IF_ERROR(cudaStreamSynchronize(stream_.get()));
  DOG_CUDA_RETURN_IF_ERROR(cudaStreamBeginCapture(stream_.get(), cudaStreamCaptureModeThreadLocal));
  const absl::Status enqueued = enqueue();
  CudaGraph graph;
  const cudaError_t ended = cudaStreamEndCapture(stream_.get(), graph.out());
  DOG_RETURN_IF_ERROR(enqueued);
  DOG_CUDA_RETURN_IF_ERROR(ended);
  DOG_CUDA_RETURN_IF_ERROR(cudaGraphInstantiate(exec.out(), graph.get(), 0));
  return absl::OkStatus();
}

absl::Status CudaSession::Init() {
  const ModelInfo& info = model_.info();
  const Graph& g = model_.graph();
  const int max_batch = info.max_batch;
  DOG_CUDA_RETURN_IF_ERROR(cudaSetDevice(model_.device()));
  DOG_CUDA_RETURN_IF_ERROR(cudaStreamCreateWithFlags(stream_.out(), cudaStreamNonBlocking));
  DOG_CUDNN_RETURN_IF_ERROR(cudnnCreate(cudnn_.out()));
  DOG_CUDNN_RETURN_IF_ERROR(cudnnSetStream(cudnn_.get(), stream_.get()));
  values_.resize(g.values.size());
  for (std::size_t v = 0; v < g.values.size(); ++v) {
    const ActShape s = Act(static_cast<int>(v), max_batch);
    DOG_RETURN_IF_ERROR(DeviceBuffer::Allocate(s.elements() * model_.element_bytes(), values_[v]));
    if (values_[v].get() != nullptr) {
      DOG_CUDA_RETURN_IF_ERROR(cudaMemset(values_[v].get(), 0, values_[v].bytes()));
    }
  }
  DOG_RETURN_IF_ERROR(
      DeviceBuffer::Allocate(max_batch * info.input.elements() * sizeof(float), engine_in_));
  engine_out_.resize(g.outputs.size());
  for (std::size_t k = 0; k < g.outputs.size(); ++k) {
    DOG_RETURN_IF_ERROR(DeviceBuffer::Allocate(
        max_batch * info.output_shapes[k].elements() * sizeof(float), engine_out_[k]));
  }
  DOG_RETURN_IF_ERROR(DeviceBuffer::Allocate(FrameInputBytes(max_batch), frame_in_));
  DOG_RETURN_IF_ERROR(DeviceBuffer::Allocate(FrameOutputBytes(max_batch), frame_out_));
  DOG_CUDA_RETURN_IF_ERROR(cudaMemset(frame_in_.get(), 0, frame_in_.bytes()));
  DOG_RETURN_IF_ERROR(PinnedBuffer::Allocate(FrameInputBytes(max_batch), pinned_in_));
  DOG_RETURN_IF_ERROR(PinnedBuffer::Allocate(FrameOutputBytes(max_batch), pinned_out_));
  {
    // Algorithms are found with a temporary workspace; the kept one is as large as they need.
    std::size_t free_bytes = 0, total = 0;
    DOG_CUDA_RETURN_IF_ERROR(cudaMemGetInfo(&free_bytes, &total));
    DeviceBuffer find_ws;
    const std::size_t find_bytes = std::min(kFindWorkspaceBytes, free_bytes / 4);
    DOG_RETURN_IF_ERROR(DeviceBuffer::Allocate(find_bytes, find_ws));
    DOG_RETURN_IF_ERROR(PlanConvs(find_ws.get(), find_bytes));
  }
  DOG_RETURN_IF_ERROR(DeviceBuffer::Allocate(workspace_bytes_, workspace_));
  for (int b = 1; b <= max_batch; ++b) {
    BatchPlan& plan = plans_[b - 1];
    DOG_RETURN_IF_ERROR(Capture([&] { return EnqueueEngine(b, plan); }, plan.engine_graph));
    DOG_RETURN_IF_ERROR(Capture([&] { return EnqueueFrame(b, plan); }, plan.frame_graph));
  }
  DOG_CUDA_RETURN_IF_ERROR(cudaStreamSynchronize(stream_.get()));
  return absl::OkStatus();
}

absl::Status CudaSession::Run(std::span<const float> input, int batch,
                              std::vector<Tensor>& outputs) {
  const ModelInfo& info = model_.info();
  DOG_RETURN_IF_ERROR(CheckRunArguments(info, input, batch));
  DOG_CUDA_RETURN_IF_ERROR(cudaSetDevice(model_.device()));
  cudaStream_t st = stream_.get();
  DOG_CUDA_RETURN_IF_ERROR(cudaMemcpyAsync(
      engine_in_.get(), input.data(), input.size() * sizeof(float), cudaMemcpyHostToDevice, st));
  DOG_CUDA_RETURN_IF_ERROR(cudaGraphLaunch(plans_[batch - 1].engine_graph.get(), st));
  outputs.resize(info.output_names.size());
  for (std::size_t k = 0; k < outputs.size(); ++k) {
    const Shape& s = info.output_shapes[k];
    Tensor& t = outputs[k];
    t.name = info.output_names[k];
    t.n = batch;
    t.c = s.c;
    t.h = s.h;
    t.w = s.w;
    t.data.resize(static_cast<std::size_t>(batch) * s.elements());
    DOG_CUDA_RETURN_IF_ERROR(cudaMemcpyAsync(t.data.data(), engine_out_[k].get(),
                                             t.data.size() * sizeof(float), cudaMemcpyDeviceToHost,
                                             st));
  }
  DOG_CUDA_RETURN_IF_ERROR(cudaStreamSynchronize(st));
  return absl::OkStatus();
}

absl::Status CudaSession::RunFrames(std::span<const Grid* const> grids, const FrameOptions& options,
                                    std::vector<FrameResult>& results) {
  const ModelInfo& info = model_.info();
  DOG_RETURN_IF_ERROR(CheckFrameArguments(info, grids, options));
  DOG_CUDA_RETURN_IF_ERROR(cudaSetDevice(model_.device()));
  const ModelDescription& d = info.description;
  const int batch = static_cast<int>(grids.size());
  const std::size_t cells = static_cast<std::size_t>(d.rows) * d.cols;
  auto* in = static_cast<unsigned char*>(pinned_in_.get());
  const float thresholds[4] = {options.occupancy_threshold,
                               options.decision_threshold.value_or(d.decision_threshold), 0, 0};
  std::memcpy(in, thresholds, kThresholdBytes);
  float* planes = reinterpret_cast<float*>(in + kThresholdBytes);
  for (int b = 0; b < batch; ++b) {
    for (int ch = 0; ch < kNumChannels; ++ch) {
      const auto plane = grids[b]->plane(static_cast<Channel>(ch));
      std::memcpy(planes + (static_cast<std::size_t>(b) * 7 + ch) * cells, plane.data(),
                  cells * sizeof(float));
    }
  }
  cudaStream_t st = stream_.get();
  DOG_CUDA_RETURN_IF_ERROR(
      cudaMemcpyAsync(frame_in_.get(), in, FrameInputBytes(batch), cudaMemcpyHostToDevice, st));
  DOG_CUDA_RETURN_IF_ERROR(cudaGraphLaunch(plans_[batch - 1].frame_graph.get(), st));
  DOG_CUDA_RETURN_IF_ERROR(cudaMemcpyAsync(pinned_out_.get(), frame_out_.get(),
                                           FrameOutputBytes(batch), cudaMemcpyDeviceToHost, st));
  DOG_CUDA_RETURN_IF_ERROR(cudaStreamSynchronize(st));
  const auto* out = static_cast<const unsigned char*>(pinned_out_.get());
  const float* prob = reinterpret_cast<const float*>(out);
  const float* angle = reinterpret_cast<const float*>(out + batch * cells * sizeof(float));
  const unsigned char* labels = out + 2 * batch * cells * sizeof(float);
  const bool orient = options.want_orientation && info.sin_output >= 0;
  results.resize(batch);
  for (int b = 0; b < batch; ++b) {
    FrameResult& r = results[b];
    r.rows = d.rows;
    r.cols = d.cols;
    r.dynamic_probability.assign(prob + b * cells, prob + (b + 1) * cells);
    r.labels.resize(cells);
    std::memcpy(r.labels.data(), labels + b * cells, cells);
    if (orient) {
      r.orientation.assign(angle + b * cells, angle + (b + 1) * cells);
    } else {
      r.orientation.clear();
    }
  }
  return absl::OkStatus();
}

absl::Status CudaSession::TimeRepeated(const std::function<absl::Status()>& enqueue, int repeats,
                                       double* ms) {
  Event start, stop;
  DOG_CUDA_RETURN_IF_ERROR(cudaEventCreate(start.out()));
  DOG_CUDA_RETURN_IF_ERROR(cudaEventCreate(stop.out()));
  DOG_RETURN_IF_ERROR(enqueue());
  DOG_CUDA_RETURN_IF_ERROR(cudaEventRecord(start.get(), stream_.get()));
  for (int r = 0; r < repeats; ++r) DOG_RETURN_IF_ERROR(enqueue());
  DOG_CUDA_RETURN_IF_ERROR(cudaEventRecord(stop.get(), stream_.get()));
  DOG_CUDA_RETURN_IF_ERROR(cudaEventSynchronize(stop.get()));
  float elapsed = 0;
  DOG_CUDA_RETURN_IF_ERROR(cudaEventElapsedTime(&elapsed, start.get(), stop.get()));
  *ms = static_cast<double>(elapsed) / repeats;
  return absl::OkStatus();
}

absl::StatusOr<DeviceTimes> CudaSession::TimeOnDevice(int batch, int repeats) {
  DOG_RETURN_IF_ERROR(CheckTimeArguments(model_.info(), batch, repeats));
  DOG_CUDA_RETURN_IF_ERROR(cudaSetDevice(model_.device()));
  const BatchPlan& plan = plans_[batch - 1];
  cudaStream_t st = stream_.get();
  DeviceTimes times;
  auto launch = [st](const GraphExec& graph) {
    return [st, &graph]() -> absl::Status {
      DOG_CUDA_RETURN_IF_ERROR(cudaGraphLaunch(graph.get(), st));
      return absl::OkStatus();
    };
  };
  DOG_RETURN_IF_ERROR(TimeRepeated(launch(plan.engine_graph), repeats, &times.engine_ms));
  DOG_RETURN_IF_ERROR(TimeRepeated(launch(plan.frame_graph), repeats, &times.frame_ms));
  auto copy = [st](void* dst, const void* src, std::size_t bytes, cudaMemcpyKind kind) {
    return [=]() -> absl::Status {
      DOG_CUDA_RETURN_IF_ERROR(cudaMemcpyAsync(dst, src, bytes, kind, st));
      return absl::OkStatus();
    };
  };
  DOG_RETURN_IF_ERROR(TimeRepeated(
      copy(frame_in_.get(), pinned_in_.get(), FrameInputBytes(batch), cudaMemcpyHostToDevice),
      repeats, &times.upload_ms));
  DOG_RETURN_IF_ERROR(TimeRepeated(
      copy(pinned_out_.get(), frame_out_.get(), FrameOutputBytes(batch), cudaMemcpyDeviceToHost),
      repeats, &times.download_ms));
  const Graph& g = model_.graph();
  for (std::size_t i = 0; i < g.nodes.size(); ++i) {
    DeviceTimes::Node node{g.nodes[i].name, OpTypeName(g.nodes[i].op), 0.0};
    if (g.nodes[i].op == OpType::kConv || g.nodes[i].op == OpType::kConvTranspose) {
      const ConvPlan& c = plan.convs[i];
      node.op += c.narrow  ? " (narrow kernel)"
                 : c.fused ? absl::StrCat(" (cudnn fused, algo ", c.algo, ")")
                           : absl::StrCat(" (cudnn algo ", c.algo, " + bias/act)");
    }
    DOG_RETURN_IF_ERROR(
        TimeRepeated([&, i] { return EnqueueNode(i, batch, plan); }, repeats, &node.ms));
    times.nodes.push_back(std::move(node));
  }
  DOG_CUDA_RETURN_IF_ERROR(cudaStreamSynchronize(st));
  return times;
}

}  // namespace dog::engine::cuda
