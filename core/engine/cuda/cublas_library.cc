#include "core/engine/cuda/cublas_library.h"

#include <dlfcn.h>

#include <string>

#include "absl/strings/str_cat.h"

namespace dog::engine::cuda {
namespace {

absl::Status CublasError(cublasStatus_t e, const char* what) {
  if (e == CUBLAS_STATUS_SUCCESS) return absl::OkStatus();
  return absl::InternalError(absl::StrCat(what, " failed: cuBLAS status ", static_cast<int>(e)));
}

template <typename F>
bool Resolve(void* library, const char* name, F& out) {
  out = reinterpret_cast<F>(dlsym(library, name));
  return out != nullptr;
}

}  // namespace

absl::StatusOr<std::unique_ptr<CublasGemm>> CublasGemm::Create(cudaStream_t stream, void* workspace,
                                                               std::size_t workspace_bytes) {
  const std::string soname = absl::StrCat("libcublas.so.", CUBLAS_VER_MAJOR);
  auto out = std::make_unique<CublasGemm>(Key{});
  out->library_ = dlopen(soname.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (out->library_ == nullptr) {
    return absl::UnavailableError(absl::StrCat("cannot open ", soname, ": ", dlerror()));
  }
  decltype(&cublasCreate_v2) create = nullptr;
  decltype(&cublasSetStream_v2) set_stream = nullptr;
  decltype(&cublasSetWorkspace_v2) set_workspace = nullptr;
  if (!Resolve(out->library_, "cublasCreate_v2", create) ||
      !Resolve(out->library_, "cublasSetStream_v2", set_stream) ||
      !Resolve(out->library_, "cublasSetWorkspace_v2", set_workspace) ||
      !Resolve(out->library_, "cublasDestroy_v2", out->destroy_) ||
      !Resolve(out->library_, "cublasGemmEx", out->gemm_)) {
    return absl::UnavailableError(absl::StrCat(soname, " lacks a function: ", dlerror()));
  }
  if (absl::Status s = CublasError(create(&out->handle_), "cublasCreate"); !s.ok()) return s;
  if (absl::Status s = CublasError(set_stream(out->handle_, stream), "cublasSetStream"); !s.ok()) {
    return s;
  }
  if (absl::Status s = CublasError(set_workspace(out->handle_, workspace, workspace_bytes),
                                   "cublasSetWorkspace");
      !s.ok()) {
    return s;
  }
  return out;
}

CublasGemm::CublasGemm(Key) {}

CublasGemm::~CublasGemm() {
  if (handle_ != nullptr) (void)destroy_(handle_);
  if (library_ != nullptr) dlclose(library_);
}

absl::Status CublasGemm::Gemm(cublasOperation_t op_a, cublasOperation_t op_b, int m, int n, int k,
                              const void* a, int lda, const void* b, int ldb, void* c, int ldc,
                              cudaDataType_t type, cublasComputeType_t compute) const {
  const float one = 1.0f, zero = 0.0f;
  return CublasError(gemm_(handle_, op_a, op_b, m, n, k, &one, a, type, lda, b, type, ldb, &zero, c,
                           type, ldc, compute, CUBLAS_GEMM_DEFAULT),
                     "cublasGemmEx");
}

}  // namespace dog::engine::cuda
