#include "core/engine/cuda/cuda_backend.h"

#include <cstddef>
#include <span>

#include "absl/strings/str_cat.h"
#include "core/engine/cuda/cuda_check.h"
#include "core/engine/cuda/cuda_model.h"
#include "core/engine/cuda/cuda_resources.h"
#include "core/engine/cuda/cuda_session.h"

namespace dog::engine::cuda {
namespace {

// Undoes a cudaHostRegister when destroyed.
class HostRegistration final : public HostMemoryPin {
 public:
  explicit HostRegistration(void* p) : registered_(p) {}

 private:
  Owned<void*, cudaHostUnregister> registered_;
};

class CudaBackend final : public Backend {
 public:
  BackendInfo Describe() const override {
    BackendInfo info;
    info.name = "cuda";
    cudaDeviceProp prop{};
    if (cudaGetDeviceProperties(&prop, 0) == cudaSuccess) {
      info.device =
          absl::StrCat(prop.name, ", sm_", prop.major, prop.minor, ", cuDNN ", cudnnGetVersion());
    }
    int count = 0;
    if (cudaGetDeviceCount(&count) == cudaSuccess) info.device_count = count;
    info.precisions = {Precision::kFp16, Precision::kTf32, Precision::kFp32};
    return info;
  }

  absl::StatusOr<std::unique_ptr<HostMemoryPin>> PinHostMemory(
      std::span<std::byte> bytes) const override {
    if (bytes.empty()) return nullptr;
    // Portable: page-locked for every device's context, so any session may copy from it.
    const cudaError_t e = cudaHostRegister(bytes.data(), bytes.size(), cudaHostRegisterPortable);
    if (e != cudaSuccess) {
      (void)cudaGetLastError();  // not sticky; clear it for the next call on this thread
      return absl::UnavailableError(
          absl::StrCat("cudaHostRegister of ", bytes.size(), " bytes: ", cudaGetErrorString(e)));
    }
    return std::make_unique<HostRegistration>(bytes.data());
  }

  absl::StatusOr<std::shared_ptr<const Model>> Load(const ImportedModel& model,
                                                    const LoadOptions& options) const override {
    int count = 0;
    if (cudaGetDeviceCount(&count) != cudaSuccess) count = 0;
    if (options.device < 0 || options.device >= count) {
      return absl::InvalidArgumentError(absl::StrCat(
          "device ", options.device, ": ", count, " CUDA device(s) visible (0..", count - 1, ")"));
    }
    auto m = CudaModel::Create(model, options);
    if (!m.ok()) return m.status();
    return std::shared_ptr<const Model>(*std::move(m));
  }
};

}  // namespace

absl::StatusOr<std::unique_ptr<Session>> CudaModel::CreateSession() const {
  auto session = std::make_unique<CudaSession>(*this);
  DOG_RETURN_IF_ERROR(session->Init());
  return session;
}

bool CudaDeviceVisible() {
  int count = 0;
  return cudaGetDeviceCount(&count) == cudaSuccess && count > 0;
}

absl::StatusOr<std::unique_ptr<Backend>> CreateCudaBackend() {
  int count = 0;
  const cudaError_t e = cudaGetDeviceCount(&count);
  if (e != cudaSuccess || count == 0) {
    return absl::UnavailableError(absl::StrCat(
        "no CUDA device visible (", e == cudaSuccess ? "0 devices" : cudaGetErrorString(e), ")"));
  }
  return std::unique_ptr<Backend>(std::make_unique<CudaBackend>());
}

}  // namespace dog::engine::cuda
