// RAII owners for CUDA, cuDNN objects used by the cuda backend. Each is move-only and releases
// its resource in the destructor (errors on release are ignored: nothing sensible can be done).
#ifndef DOG_CORE_ENGINE_CUDA_CUDA_RESOURCES_H_
#define DOG_CORE_ENGINE_CUDA_CUDA_RESOURCES_H_

#include <cuda_runtime.h>
#include <cudnn.h>

#include <cstddef>
#include <utility>

#include "absl/status/status.h"
#include "core/engine/cuda/cuda_check.h"

namespace dog::engine::cuda {

// A handle type with a destroy function, e.g. Owned<cudaStream_t, cudaStreamDestroy>.
template <typename T, auto Destroy>
class Owned {
 public:
  Owned() = default;
  explicit Owned(T v) : v_(v) {}
  Owned(Owned&& o) noexcept : v_(std::exchange(o.v_, T{})) {}
  Owned& operator=(Owned&& o) noexcept {
    if (this != &o) {
      Reset();
      v_ = std::exchange(o.v_, T{});
    }
    return *this;
  }
  Owned(const Owned&) = delete;
  Owned& operator=(const Owned&) = delete;
  ~Owned() { Reset(); }
  T get() const { return v_; }
  T* out() {
    Reset();
    return &v_;
  }
  explicit operator bool() const { return v_ != T{}; }

 private:
  void Reset() {
    if (v_ != T{}) (void)Destroy(v_);
    v_ = T{};
  }
  T v_{};
};

using Stream = Owned<cudaStream_t, cudaStreamDestroy>;
using GraphExec = Owned<cudaGraphExec_t, cudaGraphExecDestroy>;
using CudaGraph = Owned<cudaGraph_t, cudaGraphDestroy>;
using CudnnHandle = Owned<cudnnHandle_t, cudnnDestroy>;
using TensorDesc = Owned<cudnnTensorDescriptor_t, cudnnDestroyTensorDescriptor>;
using FilterDesc = Owned<cudnnFilterDescriptor_t, cudnnDestroyFilterDescriptor>;
using ConvDesc = Owned<cudnnConvolutionDescriptor_t, cudnnDestroyConvolutionDescriptor>;
using ActivationDesc = Owned<cudnnActivationDescriptor_t, cudnnDestroyActivationDescriptor>;
using Event = Owned<cudaEvent_t, cudaEventDestroy>;

// Device memory (cudaMalloc / cudaFree).
class DeviceBuffer {
 public:
  DeviceBuffer() = default;
  static absl::Status Allocate(std::size_t bytes, DeviceBuffer& out) {
    out = DeviceBuffer();
    if (bytes == 0) return absl::OkStatus();
    DOG_CUDA_RETURN_IF_ERROR(cudaMalloc(&out.ptr_, bytes));
    out.bytes_ = bytes;
    return absl::OkStatus();
  }
  DeviceBuffer(DeviceBuffer&& o) noexcept
      : ptr_(std::exchange(o.ptr_, nullptr)), bytes_(std::exchange(o.bytes_, 0)) {}
  DeviceBuffer& operator=(DeviceBuffer&& o) noexcept {
    if (this != &o) {
      Free();
      ptr_ = std::exchange(o.ptr_, nullptr);
      bytes_ = std::exchange(o.bytes_, 0);
    }
    return *this;
  }
  DeviceBuffer(const DeviceBuffer&) = delete;
  DeviceBuffer& operator=(const DeviceBuffer&) = delete;
  ~DeviceBuffer() { Free(); }
  void* get() const { return ptr_; }
  std::size_t bytes() const { return bytes_; }

 private:
  void Free() {
    if (ptr_ != nullptr) (void)cudaFree(ptr_);
    ptr_ = nullptr;
  }
  void* ptr_ = nullptr;
  std::size_t bytes_ = 0;
};

// Page-locked host memory (cudaMallocHost / cudaFreeHost), for one-copy uploads and downloads.
class PinnedBuffer {
 public:
  PinnedBuffer() = default;
  static absl::Status Allocate(std::size_t bytes, PinnedBuffer& out) {
    out = PinnedBuffer();
    if (bytes == 0) return absl::OkStatus();
    DOG_CUDA_RETURN_IF_ERROR(cudaMallocHost(&out.ptr_, bytes));
    out.bytes_ = bytes;
    return absl::OkStatus();
  }
  PinnedBuffer(PinnedBuffer&& o) noexcept
      : ptr_(std::exchange(o.ptr_, nullptr)), bytes_(std::exchange(o.bytes_, 0)) {}
  PinnedBuffer& operator=(PinnedBuffer&& o) noexcept {
    if (this != &o) {
      Free();
      ptr_ = std::exchange(o.ptr_, nullptr);
      bytes_ = std::exchange(o.bytes_, 0);
    }
    return *this;
  }
  PinnedBuffer(const PinnedBuffer&) = delete;
  PinnedBuffer& operator=(const PinnedBuffer&) = delete;
  ~PinnedBuffer() { Free(); }
  void* get() const { return ptr_; }
  std::size_t bytes() const { return bytes_; }

 private:
  void Free() {
    if (ptr_ != nullptr) (void)cudaFreeHost(ptr_);
    ptr_ = nullptr;
  }
  void* ptr_ = nullptr;
  std::size_t bytes_ = 0;
};

}  // namespace dog::engine::cuda

#endif  // DOG_CORE_ENGINE_CUDA_CUDA_RESOURCES_H_
