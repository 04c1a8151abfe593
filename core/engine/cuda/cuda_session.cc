#include "core/engine/cuda/cuda_session.h"

#include <algorithm>
#include <cstring>
#include <utility>

#include "absl/strings/str_cat.h"
#include "core/engine/cuda/cuda_check.h"
#include "core/engine/frame_path.h"
#include "core/grid/plane_codec.h"

namespace dog::engine::cuda {
namespace {

constexpr std::size_t kFindWorkspaceBytes = std::size_t{512} << 20;
// cuBLAS' recommended workspace on Hopper (32 MiB).
constexpr std::size_t kCublasWorkspaceBytes = std::size_t{32} << 20;
constexpr std::size_t kThresholdBytes = 4 * sizeof(float);

constexpr std::size_t RoundUp16(std::size_t bytes) { return (bytes + 15) / 16 * 16; }

// Whether `p` lies in host memory the CUDA driver has page-locked (cudaHostAlloc or
// cudaHostRegister), i.e. can be the source of an asynchronous copy as it is.
bool IsPageLocked(const void* p) {
  cudaPointerAttributes attributes{};
  if (cudaPointerGetAttributes(&attributes, p) != cudaSuccess) {
    (void)cudaGetLastError();
    return false;
  }
  return attributes.type == cudaMemoryTypeHost;
}

}  // namespace

ActShape CudaSession::Act(int value, int batch) const {
  const Shape& s = model_.graph().shape(value);
  return ActShape{batch, s.h, s.w, s.c, model_.Padded(s.c)};
}

std::size_t CudaSession::RawOffset() const {
  return kThresholdBytes + RoundUp16(static_cast<std::size_t>(model_.info().max_batch) *
                                     kNumChannels * sizeof(WirePlaneDesc));
}

std::size_t CudaSession::PlaneStride() const {
  const auto& d = model_.info().description;
  return RoundUp16(static_cast<std::size_t>(d.rows) * d.cols * sizeof(float));
}

std::size_t CudaSession::FrameInputBytes(int batch) const {
  return RawOffset() + static_cast<std::size_t>(batch) * kNumChannels * PlaneStride();
}

std::size_t CudaSession::FrameOutputBytes(int batch) const {
  const auto& d = model_.info().description;
  return static_cast<std::size_t>(batch) * d.rows * d.cols * (2 * sizeof(float) + 2);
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
  const float* planes = static_cast<const float*>(frame_planes_.get());
  DOG_CUDA_RETURN_IF_ERROR(LaunchDecodePlanes(
      reinterpret_cast<const WirePlaneDesc*>(base + kThresholdBytes), batch * kNumChannels,
      base + RawOffset(), cells, static_cast<float*>(frame_planes_.get()), stream_.get()));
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
  a.probability_uint8 = a.labels + batch * cells;
  a.uint8_scale = kUnitIntervalUint8.scale;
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
  DOG_RETURN_IF_ERROR(DeviceBuffer::Allocate(kCublasWorkspaceBytes, cublas_workspace_));
  if (absl::StatusOr<std::unique_ptr<CublasGemm>> gemm =
          CublasGemm::Create(stream_.get(), cublas_workspace_.get(), cublas_workspace_.bytes());
      gemm.ok()) {
    cublas_ = *std::move(gemm);
  } else {
    cublas_workspace_ = DeviceBuffer();  // no cuBLAS, no GEMM path: nothing uses the workspace
  }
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
  DOG_RETURN_IF_ERROR(DeviceBuffer::Allocate(static_cast<std::size_t>(max_batch) * kNumChannels *
                                                 info.description.rows * info.description.cols *
                                                 sizeof(float),
                                             frame_planes_));
  DOG_CUDA_RETURN_IF_ERROR(cudaMemset(frame_in_.get(), 0, frame_in_.bytes()));
  DOG_RETURN_IF_ERROR(PinnedBuffer::Allocate(FrameInputBytes(max_batch), pinned_in_));
  DOG_RETURN_IF_ERROR(PinnedBuffer::Allocate(FrameOutputBytes(max_batch), pinned_out_));
  direct_.reserve(static_cast<std::size_t>(max_batch) * kNumChannels);
  {
    // Until the first RunFrames, every plane reads as float32 zeros (what graph capture and
    // TimeOnDevice see).
    auto* descs = reinterpret_cast<WirePlaneDesc*>(static_cast<unsigned char*>(pinned_in_.get()) +
                                                   kThresholdBytes);
    for (int k = 0; k < max_batch * kNumChannels; ++k) {
      descs[k] = WirePlaneDesc{.byte_offset = k * PlaneStride(), .dtype = 1};
    }
    DOG_CUDA_RETURN_IF_ERROR(
        cudaMemcpy(static_cast<unsigned char*>(frame_in_.get()) + kThresholdBytes, descs,
                   RawOffset() - kThresholdBytes, cudaMemcpyHostToDevice));
  }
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
  // Each plane as it came over the wire when the grid kept those bytes (1 or 2 per value), else
  // its float32 values; the graph's first kernel decodes them all into frame_planes_. Wire bytes
  // in page-locked memory (Backend::PinHostMemory: a client's shared memory) are copied to the
  // device from where they are; everything else is staged in pinned_in_ and copied in runs.
  auto* descs = reinterpret_cast<WirePlaneDesc*>(in + kThresholdBytes);
  unsigned char* raw = in + RawOffset();
  std::size_t used = 0;
  direct_.clear();
  for (int b = 0; b < batch; ++b) {
    const WirePlanes* wire = grids[b]->wire_planes();
    for (int ch = 0; ch < kNumChannels; ++ch) {
      WirePlaneDesc& desc = descs[b * kNumChannels + ch];
      desc = WirePlaneDesc{.byte_offset = used};
      const PlaneDtype dtype = wire != nullptr ? wire->dtype[ch] : PlaneDtype::kFloat32;
      const std::string_view bytes = wire != nullptr ? wire->view(ch) : std::string_view();
      if (dtype != PlaneDtype::kFloat32 && bytes.size() == cells * DtypeSize(dtype)) {
        desc.dtype = static_cast<int>(dtype);
        desc.scale = wire->scale[ch];
        desc.offset = wire->offset[ch];
        if (IsPageLocked(bytes.data())) {
          direct_.push_back({RawOffset() + used, bytes.data(), bytes.size()});
        } else {
          std::memcpy(raw + used, bytes.data(), bytes.size());
        }
        used += RoundUp16(bytes.size());
      } else {
        std::memcpy(raw + used, grids[b]->plane(static_cast<Channel>(ch)).data(),
                    cells * sizeof(float));
        used += RoundUp16(cells * sizeof(float));
      }
    }
  }
  cudaStream_t st = stream_.get();
  auto* device_in = static_cast<unsigned char*>(frame_in_.get());
  std::size_t staged_from = 0;  // the staged bytes not copied yet begin here
  for (const DirectCopy& d : direct_) {
    if (d.offset > staged_from) {
      DOG_CUDA_RETURN_IF_ERROR(cudaMemcpyAsync(device_in + staged_from, in + staged_from,
                                               d.offset - staged_from, cudaMemcpyHostToDevice, st));
    }
    DOG_CUDA_RETURN_IF_ERROR(
        cudaMemcpyAsync(device_in + d.offset, d.source, d.bytes, cudaMemcpyHostToDevice, st));
    staged_from = d.offset + RoundUp16(d.bytes);
  }
  if (RawOffset() + used > staged_from) {
    DOG_CUDA_RETURN_IF_ERROR(cudaMemcpyAsync(device_in + staged_from, in + staged_from,
                                             RawOffset() + used - staged_from,
                                             cudaMemcpyHostToDevice, st));
  }
  DOG_CUDA_RETURN_IF_ERROR(cudaGraphLaunch(plans_[batch - 1].frame_graph.get(), st));
  // frame_out_ holds the batch's probabilities, then its angles, then its labels and its UINT8
  // probabilities. Only what the frames want comes back: the float planes (4 bytes a cell each)
  // in one copy, the labels and, when wanted, the UINT8 plane right after them in another.
  const bool orient = options.want_orientation && info.sin_output >= 0;
  const std::size_t plane_bytes = batch * cells * sizeof(float);
  const std::size_t floats_from = options.want_probability ? 0 : plane_bytes;
  const std::size_t floats_to = orient                     ? 2 * plane_bytes
                                : options.want_probability ? plane_bytes
                                                           : 0;
  const std::size_t labels_at = 2 * plane_bytes;
  const std::size_t labels_bytes = batch * cells * (options.want_probability_uint8 ? 2 : 1);
  auto* host_out = static_cast<unsigned char*>(pinned_out_.get());
  const auto* device_out = static_cast<const unsigned char*>(frame_out_.get());
  if (floats_to > floats_from) {
    DOG_CUDA_RETURN_IF_ERROR(cudaMemcpyAsync(host_out + floats_from, device_out + floats_from,
                                             floats_to - floats_from, cudaMemcpyDeviceToHost, st));
  }
  DOG_CUDA_RETURN_IF_ERROR(cudaMemcpyAsync(host_out + labels_at, device_out + labels_at,
                                           labels_bytes, cudaMemcpyDeviceToHost, st));
  DOG_CUDA_RETURN_IF_ERROR(cudaStreamSynchronize(st));
  const float* prob = reinterpret_cast<const float*>(host_out);
  const float* angle = reinterpret_cast<const float*>(host_out + plane_bytes);
  const unsigned char* labels = host_out + labels_at;
  const unsigned char* prob_uint8 = labels + batch * cells;
  results.resize(batch);
  for (int b = 0; b < batch; ++b) {
    FrameResult& r = results[b];
    r.rows = d.rows;
    r.cols = d.cols;
    if (options.want_probability) {
      r.dynamic_probability.assign(prob + b * cells, prob + (b + 1) * cells);
    } else {
      r.dynamic_probability.clear();
    }
    if (options.want_probability_uint8) {
      r.dynamic_probability_uint8.assign(prob_uint8 + b * cells, prob_uint8 + (b + 1) * cells);
    } else {
      r.dynamic_probability_uint8.clear();
    }
    const auto* frame_labels = reinterpret_cast<const CellLabel*>(labels + b * cells);
    r.labels.assign(frame_labels, frame_labels + cells);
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
      const ConvChoice& c = plan.convs[i].path;
      node.op += c.narrow  ? " (narrow kernel)"
                 : c.gemm  ? " (cublas gemm + bias/act)"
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
