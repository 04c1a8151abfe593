// Layout conversion, pooling, add, slice, concat, softmax and bias/activation kernels for NHWC
// activations (see kernels.h).
#include <cuda_fp16.h>

#include <cfloat>

#include "core/engine/cuda/kernels.h"

namespace dog::engine::cuda {
namespace {

constexpr int kThreads = 256;

inline unsigned Blocks(std::size_t n) {
  return static_cast<unsigned>((n + kThreads - 1) / kThreads);
}

__device__ __forceinline__ float Load(const float* p, std::size_t i) { return p[i]; }
__device__ __forceinline__ float Load(const __half* p, std::size_t i) { return __half2float(p[i]); }
__device__ __forceinline__ void Store(float* p, std::size_t i, float v) { p[i] = v; }
__device__ __forceinline__ void Store(__half* p, std::size_t i, float v) {
  p[i] = __float2half_rn(v);
}

__device__ __forceinline__ float Activate(float v, int act) {
  switch (act) {
    case 1:
      return fmaxf(v, 0.0f);
    case 2:
      return 1.0f / (1.0f + expf(-v));
    case 3:
      return tanhf(v);
    default:
      return v;
  }
}

template <typename T>
__global__ void NchwToNhwc(const float* src, T* dst, ActShape s) {
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i >= s.elements()) return;
  const int c = static_cast<int>(i % s.cp);
  std::size_t rest = i / s.cp;
  const int w = static_cast<int>(rest % s.w);
  rest /= s.w;
  const int h = static_cast<int>(rest % s.h);
  const int n = static_cast<int>(rest / s.h);
  const float v =
      c < s.c ? src[((static_cast<std::size_t>(n) * s.c + c) * s.h + h) * s.w + w] : 0.0f;
  Store(dst, i, v);
}

template <typename T>
__global__ void NhwcToNchw(const T* src, float* dst, ActShape s) {
  const std::size_t total = static_cast<std::size_t>(s.n) * s.c * s.h * s.w;
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i >= total) return;
  const int w = static_cast<int>(i % s.w);
  std::size_t rest = i / s.w;
  const int h = static_cast<int>(rest % s.h);
  rest /= s.h;
  const int c = static_cast<int>(rest % s.c);
  const int n = static_cast<int>(rest / s.c);
  dst[i] = Load(src, ((static_cast<std::size_t>(n) * s.h + h) * s.w + w) * s.cp + c);
}

template <typename T>
__global__ void MaxPool(const T* x, ActShape xs, T* y, ActShape ys, int kh, int kw, int sh, int sw,
                        int pt, int pl) {
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i >= ys.elements()) return;
  const int c = static_cast<int>(i % ys.cp);
  std::size_t rest = i / ys.cp;
  const int ow = static_cast<int>(rest % ys.w);
  rest /= ys.w;
  const int oh = static_cast<int>(rest % ys.h);
  const int n = static_cast<int>(rest / ys.h);
  float m = -FLT_MAX;
  const int h0 = oh * sh - pt, w0 = ow * sw - pl;
  for (int dh = 0; dh < kh; ++dh) {
    const int ih = h0 + dh;
    if (ih < 0 || ih >= xs.h) continue;
    for (int dw = 0; dw < kw; ++dw) {
      const int iw = w0 + dw;
      if (iw < 0 || iw >= xs.w) continue;
      m = fmaxf(m, Load(x, ((static_cast<std::size_t>(n) * xs.h + ih) * xs.w + iw) * xs.cp + c));
    }
  }
  Store(y, i, c < ys.c ? m : 0.0f);
}

template <typename T>
__global__ void Add(const T* a, const T* b, T* y, std::size_t count) {
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i < count) Store(y, i, Load(a, i) + Load(b, i));
}

template <typename T>
__global__ void Slice(const T* x, ActShape xs, T* y, ActShape ys, int c0, int h0, int w0) {
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i >= ys.elements()) return;
  const int c = static_cast<int>(i % ys.cp);
  std::size_t rest = i / ys.cp;
  const int w = static_cast<int>(rest % ys.w);
  rest /= ys.w;
  const int h = static_cast<int>(rest % ys.h);
  const int n = static_cast<int>(rest / ys.h);
  float v = 0.0f;
  if (c < ys.c) {
    v = Load(x, ((static_cast<std::size_t>(n) * xs.h + h + h0) * xs.w + w + w0) * xs.cp + c + c0);
  }
  Store(y, i, v);
}

template <typename T>
__global__ void ConcatCopy(const T* x, ActShape xs, T* y, ActShape ys, int c_offset) {
  const std::size_t total = static_cast<std::size_t>(xs.n) * xs.h * xs.w * xs.c;
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i >= total) return;
  const int c = static_cast<int>(i % xs.c);
  const std::size_t pixel = i / xs.c;
  Store(y, pixel * ys.cp + c_offset + c, Load(x, pixel * xs.cp + c));
}

template <typename T>
__global__ void Softmax(const T* x, T* y, ActShape s) {
  const std::size_t pixels = static_cast<std::size_t>(s.n) * s.h * s.w;
  const std::size_t p = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (p >= pixels) return;
  const std::size_t base = p * s.cp;
  float m = -FLT_MAX;
  for (int c = 0; c < s.c; ++c) m = fmaxf(m, Load(x, base + c));
  float sum = 0.0f;
  for (int c = 0; c < s.c; ++c) sum += expf(Load(x, base + c) - m);
  for (int c = 0; c < s.cp; ++c) {
    Store(y, base + c, c < s.c ? expf(Load(x, base + c) - m) / sum : 0.0f);
  }
}

template <typename T>
__global__ void BiasActivation(T* y, const T* bias, ActShape s, int act) {
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i >= s.elements()) return;
  const int c = static_cast<int>(i % s.cp);
  float v = Load(y, i) + (bias != nullptr ? Load(bias, c) : 0.0f);
  Store(y, i, c < s.c ? Activate(v, act) : 0.0f);
}

}  // namespace

template <typename T>
static T* As(void* p) {
  return static_cast<T*>(p);
}
template <typename T>
static const T* As(const void* p) {
  return static_cast<const T*>(p);
}

cudaError_t LaunchNchwToNhwc(DevType t, const float* src, void* dst, ActShape s, cudaStream_t st) {
  if (t == DevType::kF16) {
    if (s.elements() == 0) return cudaSuccess;
    NchwToNhwc<__half><<<Blocks(s.elements()), kThreads, 0, st>>>(src, As<__half>(dst), s);
  } else {
    if (s.elements() == 0) return cudaSuccess;
    NchwToNhwc<float><<<Blocks(s.elements()), kThreads, 0, st>>>(src, As<float>(dst), s);
  }
  return cudaGetLastError();
}

cudaError_t LaunchNhwcToNchw(DevType t, const void* src, float* dst, ActShape s, cudaStream_t st) {
  const std::size_t n = static_cast<std::size_t>(s.n) * s.c * s.h * s.w;
  if (n == 0) return cudaSuccess;
  if (t == DevType::kF16) {
    NhwcToNchw<__half><<<Blocks(n), kThreads, 0, st>>>(As<__half>(src), dst, s);
  } else {
    NhwcToNchw<float><<<Blocks(n), kThreads, 0, st>>>(As<float>(src), dst, s);
  }
  return cudaGetLastError();
}

cudaError_t LaunchMaxPool(DevType t, const void* x, ActShape xs, void* y, ActShape ys, int kh,
                          int kw, int sh, int sw, int pt, int pl, cudaStream_t st) {
  const std::size_t n = ys.elements();
  if (n == 0) return cudaSuccess;
  if (t == DevType::kF16) {
    MaxPool<__half><<<Blocks(n), kThreads, 0, st>>>(As<__half>(x), xs, As<__half>(y), ys, kh, kw,
                                                    sh, sw, pt, pl);
  } else {
    MaxPool<float><<<Blocks(n), kThreads, 0, st>>>(As<float>(x), xs, As<float>(y), ys, kh, kw, sh,
                                                   sw, pt, pl);
  }
  return cudaGetLastError();
}

cudaError_t LaunchAdd(DevType t, const void* a, const void* b, void* y, std::size_t count,
                      cudaStream_t st) {
  if (count == 0) return cudaSuccess;
  if (t == DevType::kF16) {
    Add<__half>
        <<<Blocks(count), kThreads, 0, st>>>(As<__half>(a), As<__half>(b), As<__half>(y), count);
  } else {
    Add<float><<<Blocks(count), kThreads, 0, st>>>(As<float>(a), As<float>(b), As<float>(y), count);
  }
  return cudaGetLastError();
}

cudaError_t LaunchSlice(DevType t, const void* x, ActShape xs, void* y, ActShape ys, int c0, int h0,
                        int w0, cudaStream_t st) {
  const std::size_t n = ys.elements();
  if (n == 0) return cudaSuccess;
  if (t == DevType::kF16) {
    Slice<__half><<<Blocks(n), kThreads, 0, st>>>(As<__half>(x), xs, As<__half>(y), ys, c0, h0, w0);
  } else {
    Slice<float><<<Blocks(n), kThreads, 0, st>>>(As<float>(x), xs, As<float>(y), ys, c0, h0, w0);
  }
  return cudaGetLastError();
}

cudaError_t LaunchConcatCopy(DevType t, const void* x, ActShape xs, void* y, ActShape ys,
                             int c_offset, cudaStream_t st) {
  const std::size_t n = static_cast<std::size_t>(xs.n) * xs.h * xs.w * xs.c;
  if (n == 0) return cudaSuccess;
  if (t == DevType::kF16) {
    ConcatCopy<__half>
        <<<Blocks(n), kThreads, 0, st>>>(As<__half>(x), xs, As<__half>(y), ys, c_offset);
  } else {
    ConcatCopy<float><<<Blocks(n), kThreads, 0, st>>>(As<float>(x), xs, As<float>(y), ys, c_offset);
  }
  return cudaGetLastError();
}

cudaError_t LaunchSoftmax(DevType t, const void* x, void* y, ActShape s, cudaStream_t st) {
  const std::size_t n = static_cast<std::size_t>(s.n) * s.h * s.w;
  if (n == 0) return cudaSuccess;
  if (t == DevType::kF16) {
    Softmax<__half><<<Blocks(n), kThreads, 0, st>>>(As<__half>(x), As<__half>(y), s);
  } else {
    Softmax<float><<<Blocks(n), kThreads, 0, st>>>(As<float>(x), As<float>(y), s);
  }
  return cudaGetLastError();
}

cudaError_t LaunchBiasActivation(DevType t, void* y, const void* bias, ActShape s, int act,
                                 cudaStream_t st) {
  const std::size_t n = s.elements();
  if (n == 0) return cudaSuccess;
  if (t == DevType::kF16) {
    BiasActivation<__half><<<Blocks(n), kThreads, 0, st>>>(As<__half>(y), As<__half>(bias), s, act);
  } else {
    BiasActivation<float><<<Blocks(n), kThreads, 0, st>>>(As<float>(y), As<float>(bias), s, act);
  }
  return cudaGetLastError();
}

}  // namespace dog::engine::cuda
