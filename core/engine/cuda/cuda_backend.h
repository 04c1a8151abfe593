// The cuda backend: cuDNN convolutions (NHWC; fp16 with tensor cores, TF32, or exact fp32),
// fused conv+bias+ReLU (cudnnConvolutionBiasActivationForward), deconvolution as
// cudnnConvolutionBackwardData, algorithms found once per session and batch size, all device
// memory allocated when a session is created, one CUDA graph per batch size and entry point,
// one stream and cuDNN handle per session, and the frame path as CUDA kernels (kernels.h).
#ifndef DOG_CORE_ENGINE_CUDA_CUDA_BACKEND_H_
#define DOG_CORE_ENGINE_CUDA_CUDA_BACKEND_H_

#include <memory>

#include "absl/status/statusor.h"
#include "core/engine/backend.h"

namespace dog::engine::cuda {

// UNAVAILABLE when no CUDA device is visible (or the driver is missing).
absl::StatusOr<std::unique_ptr<Backend>> CreateCudaBackend();

// True when a CUDA device is visible (tests use it to skip).
bool CudaDeviceVisible();

}  // namespace dog::engine::cuda

#endif  // DOG_CORE_ENGINE_CUDA_CUDA_BACKEND_H_
