// Status checks for CUDA runtime, cuDNN and cuBLAS calls: every call's result becomes an
// absl::Status naming the call, the error and the source line. Internal to the cuda backend.
#ifndef DOG_CORE_ENGINE_CUDA_CUDA_CHECK_H_
#define DOG_CORE_ENGINE_CUDA_CUDA_CHECK_H_

#include <cuda_runtime.h>
#include <cudnn.h>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace dog::engine::cuda {

inline absl::Status CudaStatus(cudaError_t e, const char* what, const char* file, int line) {
  if (e == cudaSuccess) return absl::OkStatus();
  const absl::StatusCode code = e == cudaErrorMemoryAllocation
                                    ? absl::StatusCode::kResourceExhausted
                                    : absl::StatusCode::kInternal;
  return absl::Status(code, absl::StrCat(what, " failed: ", cudaGetErrorName(e), " (",
                                         cudaGetErrorString(e), ") at ", file, ":", line));
}
inline absl::Status CudnnStatus(cudnnStatus_t e, const char* what, const char* file, int line) {
  if (e == CUDNN_STATUS_SUCCESS) return absl::OkStatus();
  return absl::InternalError(
      absl::StrCat(what, " failed: ", cudnnGetErrorString(e), " at ", file, ":", line));
}
}  // namespace dog::engine::cuda

#define DOG_STATUS_RETURN_IF_ERROR_(expr)       \
  do {                                          \
    if (::absl::Status _s = (expr); !_s.ok()) { \
      return _s;                                \
    }                                           \
  } while (0)
#define DOG_CUDA_RETURN_IF_ERROR(call) \
  DOG_STATUS_RETURN_IF_ERROR_(::dog::engine::cuda::CudaStatus((call), #call, __FILE__, __LINE__))
#define DOG_CUDNN_RETURN_IF_ERROR(call) \
  DOG_STATUS_RETURN_IF_ERROR_(::dog::engine::cuda::CudnnStatus((call), #call, __FILE__, __LINE__))
#define DOG_RETURN_IF_ERROR(expr) DOG_STATUS_RETURN_IF_ERROR_(expr)

#endif  // DOG_CORE_ENGINE_CUDA_CUDA_CHECK_H_
