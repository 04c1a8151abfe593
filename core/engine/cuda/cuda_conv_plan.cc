// CudaSession's convolutions: cuDNN descriptors, the algorithm search, the choice of path per
// node (docs/decisions.md D9) and the enqueueing of one convolution.
#include <algorithm>
#include <optional>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/engine/cuda/algorithm_ranking.h"
#include "core/engine/cuda/cuda_check.h"
#include "core/engine/cuda/cuda_session.h"

namespace dog::engine::cuda {
namespace {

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

// Appends every successful algorithm of a cudnnFind*AlgorithmEx result, skipping tensor-core
// algorithms for exact fp32.
template <typename Perf>
void CollectAlgorithms(const Perf* perf, int returned, Precision precision,
                       std::vector<FoundAlgorithm>& out) {
  for (int k = 0; k < returned; ++k) {
    if (perf[k].status != CUDNN_STATUS_SUCCESS || perf[k].time < 0) continue;
    if (precision == Precision::kFp32 && perf[k].mathType == CUDNN_TENSOR_OP_MATH) continue;
    out.push_back({static_cast<int>(perf[k].algo), static_cast<double>(perf[k].time)});
  }
}

// How many of cuDNN's best-ranked algorithms are timed by us: Find's own times come from single
// runs, some including first-call set-up, and may rank a slow algorithm first.
constexpr std::size_t kTimedAlgorithms = 3;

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
                                         std::size_t find_bytes, std::vector<FoundAlgorithm>& out) {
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
  if (c.path.narrow || c.path.gemm) return bytes;
  if (model_.graph().nodes[i].op == OpType::kConv) {
    DOG_CUDNN_RETURN_IF_ERROR(cudnnGetConvolutionForwardWorkspaceSize(
        cudnn_.get(), c.x.get(), c.w.get(), c.conv.get(), c.y.get(),
        static_cast<cudnnConvolutionFwdAlgo_t>(c.path.algo), &bytes));
  } else {
    DOG_CUDNN_RETURN_IF_ERROR(cudnnGetConvolutionBackwardDataWorkspaceSize(
        cudnn_.get(), c.w.get(), c.x.get(), c.conv.get(), c.y.get(),
        static_cast<cudnnConvolutionBwdDataAlgo_t>(c.path.algo), &bytes));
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
    for (int b = 1; b <= max_batch; ++b) {
      DOG_RETURN_IF_ERROR(DescribeConv(i, b, plans_[b - 1].convs[i]));
    }
    // Algorithms: those cuDNN found at every probe, by the sum of their per-frame times.
    std::vector<AlgorithmProbe> found(probes.size());
    for (std::size_t p = 0; p < probes.size(); ++p) {
      found[p].batch = probes[p];
      DOG_RETURN_IF_ERROR(
          FindAlgorithms(i, plans_[probes[p] - 1].convs[i], find_ws, find_bytes, found[p].found));
    }
    std::vector<int> ranked = RankAlgorithms(found);
    if (ranked.size() > kTimedAlgorithms) ranked.resize(kTimedAlgorithms);
    if (ranked.empty() && !NarrowFits(i) && !GemmFits(i)) {
      return absl::UnimplementedError(
          absl::StrCat("cuDNN has no algorithm for ", OpTypeName(n.op), " node '", n.name, "'"));
    }
    ConvChoice choice;
    DOG_RETURN_IF_ERROR(ChooseConvPath(i, probes, ranked, find_ws, find_bytes, choice));
    for (int b = 1; b <= max_batch; ++b) {
      ConvPlan& c = plans_[b - 1].convs[i];
      c.path = choice;
      absl::StatusOr<std::size_t> bytes = WorkspaceFor(i, c);
      if (!bytes.ok()) {
        return absl::InternalError(
            absl::StrCat("cuDNN algorithm ", c.path.algo, " of ", OpTypeName(n.op), " node '",
                         n.name, "' fails at batch ", b, ": ", bytes.status().message()));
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
  if (c.path.narrow) {
    DOG_CUDA_RETURN_IF_ERROR(LaunchNarrowDeconv(
        t, x, xs, w.filter.get(), w.bias.get(), y, ys, n.kernel[0], n.kernel[1], n.stride[0],
        n.stride[1], n.pads[0], n.pads[1], ActivationCode(n.activation), st));
    return absl::OkStatus();
  }
  if (c.path.gemm) {
    DOG_RETURN_IF_ERROR(EnqueueGemm(i, batch, x, w.filter.get(), y));
    DOG_CUDA_RETURN_IF_ERROR(
        LaunchBiasActivation(t, y, w.bias.get(), ys, ActivationCode(n.activation), st));
    return absl::OkStatus();
  }
  if (c.path.fused) {
    DOG_CUDNN_RETURN_IF_ERROR(cudnnConvolutionBiasActivationForward(
        cudnn_.get(), &one, c.x.get(), x, c.w.get(), w.filter.get(), c.conv.get(),
        static_cast<cudnnConvolutionFwdAlgo_t>(c.path.algo), workspace, workspace_bytes, &zero,
        c.y.get(), y, c.bias.get(), w.bias.get(), c.relu.get(), c.y.get(), y));
    return absl::OkStatus();
  }
  if (n.op == OpType::kConv) {
    DOG_CUDNN_RETURN_IF_ERROR(
        cudnnConvolutionForward(cudnn_.get(), &one, c.x.get(), x, c.w.get(), w.filter.get(),
                                c.conv.get(), static_cast<cudnnConvolutionFwdAlgo_t>(c.path.algo),
                                workspace, workspace_bytes, &zero, c.y.get(), y));
  } else {
    DOG_CUDNN_RETURN_IF_ERROR(cudnnConvolutionBackwardData(
        cudnn_.get(), &one, c.w.get(), w.filter.get(), c.x.get(), x, c.conv.get(),
        static_cast<cudnnConvolutionBwdDataAlgo_t>(c.path.algo), workspace, workspace_bytes, &zero,
        c.y.get(), y));
  }
  DOG_CUDA_RETURN_IF_ERROR(
      LaunchBiasActivation(t, y, w.bias.get(), ys, ActivationCode(n.activation), st));
  return absl::OkStatus();
}

bool CudaSession::GemmFits(std::size_t i) const {
  const Node& n = model_.graph().nodes[i];
  return cublas_ != nullptr && n.op == OpType::kConv && n.group == 1 && n.kernel[0] == 1 &&
         n.kernel[1] == 1 && n.stride[0] == 1 && n.stride[1] == 1 && n.dilation[0] == 1 &&
         n.dilation[1] == 1 && n.pads[0] == 0 && n.pads[1] == 0 && n.pads[2] == 0 && n.pads[3] == 0;
}

absl::Status CudaSession::EnqueueGemm(std::size_t i, int batch, const void* x, const void* filter,
                                      void* y) {
  const Node& n = model_.graph().nodes[i];
  const ActShape xs = Act(n.inputs[0], batch), ys = Act(n.output, batch);
  // Row-major x[rows][Cp], filter[Kp][Cp], y[rows][Kp] are column-major Cp x rows, Cp x Kp and
  // Kp x rows: y = filter^T * x in cuBLAS' terms. fp16 accumulates in fp32 as cuDNN does.
  const int rows = xs.n * xs.h * xs.w;
  const bool half = model_.type() == DevType::kF16;
  const cudaDataType_t dt = half ? CUDA_R_16F : CUDA_R_32F;
  const Precision precision = model_.info().precision;
  const cublasComputeType_t compute =
      precision == Precision::kTf32 ? CUBLAS_COMPUTE_32F_FAST_TF32 : CUBLAS_COMPUTE_32F;
  return cublas_->Gemm(CUBLAS_OP_T, CUBLAS_OP_N, ys.cp, rows, xs.cp, filter, xs.cp, x, xs.cp, y,
                       ys.cp, dt, compute);
}

bool CudaSession::NarrowFits(std::size_t i) const {
  const Node& n = model_.graph().nodes[i];
  return n.op == OpType::kConvTranspose && n.dilation[0] == 1 && n.dilation[1] == 1 &&
         Act(n.inputs[0], 1).c <= kMaxNarrowChannels && Act(n.output, 1).cp <= kMaxNarrowChannels;
}

absl::Status CudaSession::ChooseConvPath(std::size_t i, const std::vector<int>& probes,
                                         const std::vector<int>& algorithms, void* find_ws,
                                         std::size_t find_bytes, ConvChoice& choice) {
  const Node& n = model_.graph().nodes[i];
  // Per-frame device time of one path summed over the probe batch sizes; nullopt when the path
  // cannot run (cuDNN refuses the fused call for this algorithm, say).
  auto score = [&](const ConvChoice& path) -> std::optional<double> {
    double total = 0;
    for (int b : probes) {
      ConvPlan& c = plans_[b - 1].convs[i];
      c.path = path;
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
  for (const int algo : algorithms) {
    // cuDNN may run its fused call as three kernels; our bias + activation pass may win.
    if (n.op == OpType::kConv && n.activation == Activation::kRelu) {
      candidates.push_back({algo, /*fused=*/true, false});
    }
    candidates.push_back({algo, false, false});
  }
  if (NarrowFits(i)) candidates.push_back({-1, false, /*narrow=*/true});
  if (GemmFits(i)) candidates.push_back({-1, false, false, /*gemm=*/true});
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

}  // namespace dog::engine::cuda
