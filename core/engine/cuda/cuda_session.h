// A session of the cuda backend: its own stream and cuDNN handle, every activation buffer, the
// cuDNN workspace, staging buffers and one CUDA graph per batch size and entry point (engine
// only, frame path), all created in Init so that Run/RunFrames allocate nothing.
#ifndef DOG_CORE_ENGINE_CUDA_CUDA_SESSION_H_
#define DOG_CORE_ENGINE_CUDA_CUDA_SESSION_H_

#include <functional>
#include <memory>
#include <utility>
#include <vector>

#include "core/engine/backend.h"
#include "core/engine/cuda/algorithm_ranking.h"
#include "core/engine/cuda/cublas_library.h"
#include "core/engine/cuda/cuda_model.h"
#include "core/engine/cuda/cuda_resources.h"

namespace dog::engine::cuda {

class CudaSession final : public Session {
 public:
  explicit CudaSession(const CudaModel& model) : model_(model) {}
  absl::Status Init();

  absl::Status Run(std::span<const float> input, int batch, std::vector<Tensor>& outputs) override;
  absl::Status RunFrames(std::span<const Grid* const> grids, const FrameOptions& options,
                         std::vector<FrameResult>& results) override;
  absl::StatusOr<DeviceTimes> TimeOnDevice(int batch, int repeats) override;

 private:
  // How one convolution node runs, the same at every batch size.
  struct ConvChoice {
    int algo = -1;        // cuDNN algorithm; -1: none (narrow or gemm)
    bool fused = false;   // ReLU conv through cudnnConvolutionBiasActivationForward
    bool narrow = false;  // ConvTranspose through LaunchNarrowDeconv, not cuDNN
    bool gemm = false;    // 1 x 1 Conv as one cuBLAS GEMM over the NHWC rows, then bias/act
  };
  struct ConvPlan {
    TensorDesc x, y, bias;
    FilterDesc w;
    ConvDesc conv;
    ActivationDesc relu;
    ConvChoice path;
  };
  struct BatchPlan {
    std::vector<ConvPlan> convs;  // per node
    GraphExec engine_graph;
    GraphExec frame_graph;
  };

  ActShape Act(int value, int batch) const;
  // Descriptors of conv node i at this batch size.
  absl::Status DescribeConv(std::size_t i, int batch, ConvPlan& c);
  // Every algorithm cuDNN can run node i with at c's batch size, with Find's time.
  absl::Status FindAlgorithms(std::size_t i, const ConvPlan& c, void* find_ws,
                              std::size_t find_bytes, std::vector<FoundAlgorithm>& out);
  // Workspace bytes c's algorithm needs at c's batch size (0 for the narrow kernel and the GEMM).
  absl::StatusOr<std::size_t> WorkspaceFor(std::size_t i, const ConvPlan& c);
  // Fills every batch plan's convolutions: per node one algorithm and path (ChooseConvPath),
  // chosen by per-frame device time at batch 1 and max_batch; sizes workspace_bytes_.
  absl::Status PlanConvs(void* find_ws, std::size_t find_bytes);
  // Whether node i is a ConvTranspose that LaunchNarrowDeconv can run.
  bool NarrowFits(std::size_t i) const;
  // Whether node i is a 1 x 1 Conv (stride 1, no padding or dilation, one group): in NHWC its
  // output rows are its input rows times the filter, one GEMM.
  bool GemmFits(std::size_t i) const;
  // y[rows][K] = x[rows][C] * filter[K][C]^T of 1 x 1 conv node i at this batch size.
  absl::Status EnqueueGemm(std::size_t i, int batch, const void* x, const void* filter, void* y);
  // Times each way to run node i at the probe batch sizes (each of `algorithms` with fused or
  // unfused bias + ReLU, the narrow deconvolution kernel, the GEMM) and leaves the fastest in
  // `choice`.
  absl::Status ChooseConvPath(std::size_t i, const std::vector<int>& probes,
                              const std::vector<int>& algorithms, void* find_ws,
                              std::size_t find_bytes, ConvChoice& choice);
  absl::Status EnqueueConv(std::size_t i, int batch, const ConvPlan& c, void* workspace,
                           std::size_t workspace_bytes);
  absl::Status EnqueueNode(std::size_t i, int batch, const BatchPlan& plan);
  absl::Status EnqueueNetwork(int batch, const BatchPlan& plan);
  // *ms = mean device milliseconds of `enqueue` over `repeats` runs after one untimed run.
  absl::Status TimeRepeated(const std::function<absl::Status()>& enqueue, int repeats, double* ms);
  absl::Status EnqueueEngine(int batch, const BatchPlan& plan);
  absl::Status EnqueueFrame(int batch, const BatchPlan& plan);
  absl::Status Capture(const std::function<absl::Status()>& enqueue, GraphExec& exec);
  // frame_in_ layout: [thresholds: 4 floats][WirePlaneDesc x max_batch x 7, padded to 16 bytes]
  // [raw planes from RawOffset(): at most batch x 7 x PlaneStride() bytes].
  std::size_t RawOffset() const;
  std::size_t PlaneStride() const;               // one float32 plane, rounded up to 16 bytes
  std::size_t FrameInputBytes(int batch) const;  // the most a batch uploads
  std::size_t FrameOutputBytes(int batch) const;

  const CudaModel& model_;
  Stream stream_;
  CudnnHandle cudnn_;
  DeviceBuffer cublas_workspace_;  // given to cuBLAS so that it allocates nothing while captured
  std::unique_ptr<CublasGemm> cublas_;  // null when libcublas cannot be opened: no gemm path
  std::vector<DeviceBuffer> values_;    // per graph value, sized for max_batch
  DeviceBuffer workspace_;
  DeviceBuffer engine_in_;
  std::vector<DeviceBuffer> engine_out_;
  DeviceBuffer frame_in_;      // as uploaded (see RawOffset)
  DeviceBuffer frame_planes_;  // decoded: n x 7 x cells float32, what the encoder reads
  DeviceBuffer frame_out_;     // [probability][angle] n x cells float, [labels][UINT8 probability]
                               // n x cells bytes
  PinnedBuffer pinned_in_, pinned_out_;
  // RunFrames' planes copied from page-locked wire bytes instead of pinned_in_ (offsets into
  // frame_in_, ascending); reused across calls.
  struct DirectCopy {
    std::size_t offset;
    const void* source;
    std::size_t bytes;
  };
  std::vector<DirectCopy> direct_;
  std::vector<BatchPlan> plans_;  // index batch - 1
  std::size_t workspace_bytes_ = 0;
};

}  // namespace dog::engine::cuda

#endif  // DOG_CORE_ENGINE_CUDA_CUDA_SESSION_H_
