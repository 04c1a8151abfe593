// cuBLAS for one cuda session, opened with dlopen instead of linked. libcublasLt carries ~94 KB
// of static TLS; linked into a process, glibc reserves it in every thread's stack, and threads
// created with small stacks (civetweb's, behind the Prometheus endpoint) fail to start. Opened
// with dlopen, its TLS is allocated on demand and other threads are unaffected.
#ifndef DOG_CORE_ENGINE_CUDA_CUBLAS_LIBRARY_H_
#define DOG_CORE_ENGINE_CUDA_CUBLAS_LIBRARY_H_

#include <cublas_v2.h>
#include <cuda_runtime.h>

#include <memory>

#include "absl/status/statusor.h"

namespace dog::engine::cuda {

// A cuBLAS handle bound to one stream and one caller-owned workspace (so that cuBLAS allocates
// nothing while a CUDA graph is captured). Not thread-safe: used by its session only.
class CublasGemm {
  struct Key {};  // private: only Create can name it

 public:
  // Opens libcublas, creates the handle on `stream` with `workspace` (bytes, device memory that
  // outlives this object). Unavailable when the library or one of its functions is missing.
  static absl::StatusOr<std::unique_ptr<CublasGemm>> Create(cudaStream_t stream, void* workspace,
                                                            std::size_t workspace_bytes);
  explicit CublasGemm(Key);  // public for make_unique; callers use Create
  ~CublasGemm();
  CublasGemm(const CublasGemm&) = delete;
  CublasGemm& operator=(const CublasGemm&) = delete;

  // Column-major C[m x n] = op(A) * op(B) (cublasGemmEx, alpha 1, beta 0), enqueued on the stream.
  absl::Status Gemm(cublasOperation_t op_a, cublasOperation_t op_b, int m, int n, int k,
                    const void* a, int lda, const void* b, int ldb, void* c, int ldc,
                    cudaDataType_t type, cublasComputeType_t compute) const;

 private:
  void* library_ = nullptr;  // dlopen handle
  cublasHandle_t handle_ = nullptr;
  decltype(&cublasDestroy_v2) destroy_ = nullptr;
  // cublasGemmEx with a cublasComputeType_t (the header also declares a cudaDataType overload).
  using GemmEx = cublasStatus_t (*)(cublasHandle_t, cublasOperation_t, cublasOperation_t, int, int,
                                    int, const void*, const void*, cudaDataType, int, const void*,
                                    cudaDataType, int, const void*, void*, cudaDataType, int,
                                    cublasComputeType_t, cublasGemmAlgo_t);
  GemmEx gemm_ = nullptr;
};

}  // namespace dog::engine::cuda

#endif  // DOG_CORE_ENGINE_CUDA_CUBLAS_LIBRARY_H_
