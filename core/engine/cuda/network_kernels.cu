// Layout conversion, pooling, add, slice, concat, softmax, bias/activation and narrow
// deconvolution kernels for NHWC activations (see kernels.h).
//
// Every kernel is instantiated for two index types: 32-bit when the tensors it touches have
// fewer than 2^32 elements (every shipped model up to max_batch 64), 64-bit otherwise; the
// launchers pick. fp16 activations have cp % 8 == 0, so the fp16 elementwise kernels move eight
// channels (16 bytes) per thread.
#include <cuda_fp16.h>

#include <algorithm>
#include <cfloat>
#include <cstdint>

#include "core/engine/cuda/kernels.h"

namespace dog::engine::cuda {
namespace {

constexpr int kThreads = 256;
constexpr int kLanes = 8;  // fp16 channels per 16-byte vector

inline unsigned Blocks(std::size_t n) {
  return static_cast<unsigned>((n + kThreads - 1) / kThreads);
}

// Runs f(uint32_t{}) when `largest` elements are addressable with 32 bits, else f(size_t{}).
template <typename F>
cudaError_t WithIndex(std::size_t largest, F&& f) {
  if (largest < (std::size_t{1} << 32)) return f(uint32_t{});
  return f(std::size_t{});
}

__device__ __forceinline__ float Load(const float* p, std::size_t i) { return p[i]; }
__device__ __forceinline__ float Load(const __half* p, std::size_t i) { return __half2float(p[i]); }
__device__ __forceinline__ void Store(float* p, std::size_t i, float v) { p[i] = v; }
__device__ __forceinline__ void Store(__half* p, std::size_t i, float v) {
  p[i] = __float2half_rn(v);
}

// Eight fp16 values, loaded and stored as one 16-byte access.
struct Half8 {
  __half2 v[4];
};
__device__ __forceinline__ Half8 Load8(const __half* p, std::size_t i) {
  const uint4 raw = *reinterpret_cast<const uint4*>(p + i);
  return *reinterpret_cast<const Half8*>(&raw);
}
__device__ __forceinline__ void Store8(__half* p, std::size_t i, const Half8& h) {
  *reinterpret_cast<uint4*>(p + i) = *reinterpret_cast<const uint4*>(&h);
}
__device__ __forceinline__ void ToFloat(const Half8& h, float f[kLanes]) {
  for (int k = 0; k < 4; ++k) {
    const float2 t = __half22float2(h.v[k]);
    f[2 * k] = t.x;
    f[2 * k + 1] = t.y;
  }
}
__device__ __forceinline__ Half8 FromFloat(const float f[kLanes]) {
  Half8 h;
  for (int k = 0; k < 4; ++k) h.v[k] = __floats2half2_rn(f[2 * k], f[2 * k + 1]);
  return h;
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

// Position of the group of `lanes` channels with flat index i in an NHWC tensor of shape s
// (channels fastest, cp / lanes groups per pixel).
struct NhwcIndex {
  int n, h, w, c;
};
template <typename I>
__device__ __forceinline__ NhwcIndex Locate(I i, const ActShape& s, int lanes) {
  const int groups = s.cp / lanes;
  NhwcIndex p;
  p.c = static_cast<int>(i % groups) * lanes;
  I rest = i / groups;
  p.w = static_cast<int>(rest % s.w);
  rest /= s.w;
  p.h = static_cast<int>(rest % s.h);
  p.n = static_cast<int>(rest / s.h);
  return p;
}

// Stores eight channels starting at channel c, those at or past `real` (padding) as 0.
__device__ __forceinline__ void Store8Padded(__half* y, std::size_t i, float f[kLanes], int c,
                                             int real) {
  for (int k = 0; k < kLanes; ++k) {
    if (c + k >= real) f[k] = 0.0f;
  }
  Store8(y, i, FromFloat(f));
}

template <typename T, typename I>
__global__ void NchwToNhwc(const float* src, T* dst, ActShape s) {
  const I i = blockIdx.x * static_cast<I>(blockDim.x) + threadIdx.x;
  if (i >= static_cast<I>(s.elements())) return;
  const NhwcIndex p = Locate(i, s, 1);
  const float v =
      p.c < s.c ? src[((static_cast<I>(p.n) * s.c + p.c) * s.h + p.h) * s.w + p.w] : 0.0f;
  Store(dst, i, v);
}

template <typename T, typename I>
__global__ void NhwcToNchw(const T* src, float* dst, ActShape s) {
  const I total = static_cast<I>(s.n) * s.c * s.h * s.w;
  const I i = blockIdx.x * static_cast<I>(blockDim.x) + threadIdx.x;
  if (i >= total) return;
  const int w = static_cast<int>(i % s.w);
  I rest = i / s.w;
  const int h = static_cast<int>(rest % s.h);
  rest /= s.h;
  const int c = static_cast<int>(rest % s.c);
  const int n = static_cast<int>(rest / s.c);
  dst[i] = Load(src, ((static_cast<I>(n) * s.h + h) * s.w + w) * s.cp + c);
}

// fp32: one thread per output element.
template <typename I>
__global__ void MaxPoolF32(const float* x, ActShape xs, float* y, ActShape ys, int kh, int kw,
                           int sh, int sw, int pt, int pl) {
  const I i = blockIdx.x * static_cast<I>(blockDim.x) + threadIdx.x;
  if (i >= static_cast<I>(ys.elements())) return;
  const auto [n, oh, ow, c] = Locate(i, ys, 1);
  float m = -FLT_MAX;
  const int h0 = oh * sh - pt, w0 = ow * sw - pl;
  for (int dh = 0; dh < kh; ++dh) {
    const int ih = h0 + dh;
    if (ih < 0 || ih >= xs.h) continue;
    for (int dw = 0; dw < kw; ++dw) {
      const int iw = w0 + dw;
      if (iw < 0 || iw >= xs.w) continue;
      m = fmaxf(m, x[((static_cast<I>(n) * xs.h + ih) * xs.w + iw) * xs.cp + c]);
    }
  }
  y[i] = c < ys.c ? m : 0.0f;
}

// fp16: one thread per output pixel and group of eight channels.
template <typename I>
__global__ void MaxPoolF16(const __half* x, ActShape xs, __half* y, ActShape ys, int kh, int kw,
                           int sh, int sw, int pt, int pl) {
  const I i = blockIdx.x * static_cast<I>(blockDim.x) + threadIdx.x;
  if (i >= static_cast<I>(ys.elements() / kLanes)) return;
  const auto [n, oh, ow, c] = Locate(i, ys, kLanes);
  const __half2 lowest = __half2half2(__ushort_as_half(0xFC00));  // -inf
  Half8 m{{lowest, lowest, lowest, lowest}};
  const int h0 = oh * sh - pt, w0 = ow * sw - pl;
  for (int dh = 0; dh < kh; ++dh) {
    const int ih = h0 + dh;
    if (ih < 0 || ih >= xs.h) continue;
    for (int dw = 0; dw < kw; ++dw) {
      const int iw = w0 + dw;
      if (iw < 0 || iw >= xs.w) continue;
      const Half8 v = Load8(x, ((static_cast<I>(n) * xs.h + ih) * xs.w + iw) * xs.cp + c);
      for (int k = 0; k < 4; ++k) m.v[k] = __hmax2(m.v[k], v.v[k]);
    }
  }
  float f[kLanes];
  ToFloat(m, f);
  Store8Padded(y, i * kLanes, f, c, ys.c);
}

template <typename T, typename I>
__global__ void Add(const T* a, const T* b, T* y, I count) {
  const I i = blockIdx.x * static_cast<I>(blockDim.x) + threadIdx.x;
  if (i < count) Store(y, i, Load(a, i) + Load(b, i));
}

template <typename I>
__global__ void AddF16x8(const __half* a, const __half* b, __half* y, I groups) {
  const I i = blockIdx.x * static_cast<I>(blockDim.x) + threadIdx.x;
  if (i >= groups) return;
  float fa[kLanes], fb[kLanes];
  ToFloat(Load8(a, i * kLanes), fa);
  ToFloat(Load8(b, i * kLanes), fb);
  for (int k = 0; k < kLanes; ++k) fa[k] += fb[k];
  Store8(y, i * kLanes, FromFloat(fa));
}

// `lanes` channels per thread: 8 (fp16 with c0 % 8 == 0) or 1.
template <typename T, typename I>
__global__ void Slice(const T* x, ActShape xs, T* y, ActShape ys, int c0, int h0, int w0,
                      int lanes) {
  const I i = blockIdx.x * static_cast<I>(blockDim.x) + threadIdx.x;
  if (i >= static_cast<I>(ys.elements() / lanes)) return;
  const auto [n, h, w, c] = Locate(i, ys, lanes);
  const I src = ((static_cast<I>(n) * xs.h + h + h0) * xs.w + w + w0) * xs.cp + c + c0;
  if constexpr (sizeof(T) == 2) {
    if (lanes == kLanes) {
      float f[kLanes];
      ToFloat(Load8(x, src), f);
      Store8Padded(y, i * kLanes, f, c, ys.c);
      return;
    }
  }
  Store(y, i, c < ys.c ? Load(x, src) : 0.0f);
}

template <typename T, typename I>
__global__ void ConcatCopy(const T* x, ActShape xs, T* y, ActShape ys, int c_offset) {
  const I total = static_cast<I>(xs.n) * xs.h * xs.w * xs.c;
  const I i = blockIdx.x * static_cast<I>(blockDim.x) + threadIdx.x;
  if (i >= total) return;
  const int c = static_cast<int>(i % xs.c);
  const I pixel = i / xs.c;
  Store(y, pixel * ys.cp + c_offset + c, Load(x, pixel * xs.cp + c));
}

template <typename T, typename I>
__global__ void Softmax(const T* x, T* y, ActShape s) {
  const I pixels = static_cast<I>(s.n) * s.h * s.w;
  const I p = blockIdx.x * static_cast<I>(blockDim.x) + threadIdx.x;
  if (p >= pixels) return;
  const I base = p * s.cp;
  float m = -FLT_MAX;
  for (int c = 0; c < s.c; ++c) m = fmaxf(m, Load(x, base + c));
  float sum = 0.0f;
  for (int c = 0; c < s.c; ++c) sum += expf(Load(x, base + c) - m);
  for (int c = 0; c < s.cp; ++c) {
    Store(y, base + c, c < s.c ? expf(Load(x, base + c) - m) / sum : 0.0f);
  }
}

template <typename I>
__global__ void BiasActivationF32(float* y, const float* bias, ActShape s, int act) {
  const I i = blockIdx.x * static_cast<I>(blockDim.x) + threadIdx.x;
  if (i >= static_cast<I>(s.elements())) return;
  const int c = static_cast<int>(i % s.cp);
  const float v = y[i] + (bias != nullptr ? bias[c] : 0.0f);
  y[i] = c < s.c ? Activate(v, act) : 0.0f;
}

template <typename I>
__global__ void BiasActivationF16(__half* y, const __half* bias, ActShape s, int act) {
  const I i = blockIdx.x * static_cast<I>(blockDim.x) + threadIdx.x;
  if (i >= static_cast<I>(s.elements() / kLanes)) return;
  const int c = static_cast<int>(i % (s.cp / kLanes)) * kLanes;
  float f[kLanes], b[kLanes] = {0, 0, 0, 0, 0, 0, 0, 0};
  ToFloat(Load8(y, i * kLanes), f);
  if (bias != nullptr) ToFloat(Load8(bias, c), b);
  for (int k = 0; k < kLanes; ++k) f[k] = c + k < s.c ? Activate(f[k] + b[k], act) : 0.0f;
  Store8(y, i * kLanes, FromFloat(f));
}

// One thread per output pixel: y[., co] = act(bias[co] + sum over the taps that reach the pixel
// and ci < xs.c of x[., ci] * w[ci][ky][kx][co]), float accumulation, padded channels 0.
template <typename T, typename I>
__global__ void NarrowDeconv(const T* x, ActShape xs, const T* w, const T* bias, T* y, ActShape ys,
                             int kh, int kw, int sh, int sw, int pt, int pl, int act) {
  const I pixels = static_cast<I>(ys.n) * ys.h * ys.w;
  const I p = blockIdx.x * static_cast<I>(blockDim.x) + threadIdx.x;
  if (p >= pixels) return;
  const int ox = static_cast<int>(p % ys.w);
  const I rest = p / ys.w;
  const int oy = static_cast<int>(rest % ys.h);
  const int n = static_cast<int>(rest / ys.h);
  float acc[kMaxNarrowChannels];
#pragma unroll
  for (int co = 0; co < kMaxNarrowChannels; ++co) {
    acc[co] = co < ys.c && bias != nullptr ? Load(bias, co) : 0.0f;
  }
  for (int ky = (oy + pt) % sh; ky < kh; ky += sh) {
    const int iy = (oy + pt - ky) / sh;
    if (iy < 0 || iy >= xs.h) continue;
    for (int kx = (ox + pl) % sw; kx < kw; kx += sw) {
      const int ix = (ox + pl - kx) / sw;
      if (ix < 0 || ix >= xs.w) continue;
      const I xp = ((static_cast<I>(n) * xs.h + iy) * xs.w + ix) * xs.cp;
      for (int ci = 0; ci < xs.c; ++ci) {
        const float xv = Load(x, xp + ci);
        const I wp = ((static_cast<I>(ci) * kh + ky) * kw + kx) * ys.cp;
#pragma unroll
        for (int co = 0; co < kMaxNarrowChannels; ++co) {
          if (co < ys.c) acc[co] += xv * Load(w, wp + co);
        }
      }
    }
  }
  const I yp = p * ys.cp;
#pragma unroll
  for (int co = 0; co < kMaxNarrowChannels; ++co) {
    if (co < ys.cp) Store(y, yp + co, co < ys.c ? Activate(acc[co], act) : 0.0f);
  }
}

template <typename T>
T* As(void* p) {
  return static_cast<T*>(p);
}
template <typename T>
const T* As(const void* p) {
  return static_cast<const T*>(p);
}

}  // namespace

cudaError_t LaunchNchwToNhwc(DevType t, const float* src, void* dst, ActShape s, cudaStream_t st) {
  const std::size_t n = s.elements();
  if (n == 0) return cudaSuccess;
  return WithIndex(n, [&](auto index) {
    using I = decltype(index);
    if (t == DevType::kF16) {
      NchwToNhwc<__half, I><<<Blocks(n), kThreads, 0, st>>>(src, As<__half>(dst), s);
    } else {
      NchwToNhwc<float, I><<<Blocks(n), kThreads, 0, st>>>(src, As<float>(dst), s);
    }
    return cudaGetLastError();
  });
}

cudaError_t LaunchNhwcToNchw(DevType t, const void* src, float* dst, ActShape s, cudaStream_t st) {
  const std::size_t n = static_cast<std::size_t>(s.n) * s.c * s.h * s.w;
  if (n == 0) return cudaSuccess;
  return WithIndex(s.elements(), [&](auto index) {
    using I = decltype(index);
    if (t == DevType::kF16) {
      NhwcToNchw<__half, I><<<Blocks(n), kThreads, 0, st>>>(As<__half>(src), dst, s);
    } else {
      NhwcToNchw<float, I><<<Blocks(n), kThreads, 0, st>>>(As<float>(src), dst, s);
    }
    return cudaGetLastError();
  });
}

cudaError_t LaunchMaxPool(DevType t, const void* x, ActShape xs, void* y, ActShape ys, int kh,
                          int kw, int sh, int sw, int pt, int pl, cudaStream_t st) {
  const std::size_t n = ys.elements();
  if (n == 0) return cudaSuccess;
  return WithIndex(std::max(xs.elements(), n), [&](auto index) {
    using I = decltype(index);
    if (t == DevType::kF16) {
      MaxPoolF16<I><<<Blocks(n / kLanes), kThreads, 0, st>>>(As<__half>(x), xs, As<__half>(y), ys,
                                                             kh, kw, sh, sw, pt, pl);
    } else {
      MaxPoolF32<I><<<Blocks(n), kThreads, 0, st>>>(As<float>(x), xs, As<float>(y), ys, kh, kw, sh,
                                                    sw, pt, pl);
    }
    return cudaGetLastError();
  });
}

cudaError_t LaunchAdd(DevType t, const void* a, const void* b, void* y, std::size_t count,
                      cudaStream_t st) {
  if (count == 0) return cudaSuccess;
  return WithIndex(count, [&](auto index) {
    using I = decltype(index);
    if (t == DevType::kF16 && count % kLanes == 0) {
      const std::size_t groups = count / kLanes;
      AddF16x8<I><<<Blocks(groups), kThreads, 0, st>>>(As<__half>(a), As<__half>(b), As<__half>(y),
                                                       static_cast<I>(groups));
    } else if (t == DevType::kF16) {
      Add<__half, I><<<Blocks(count), kThreads, 0, st>>>(As<__half>(a), As<__half>(b),
                                                         As<__half>(y), static_cast<I>(count));
    } else {
      Add<float, I><<<Blocks(count), kThreads, 0, st>>>(As<float>(a), As<float>(b), As<float>(y),
                                                        static_cast<I>(count));
    }
    return cudaGetLastError();
  });
}

cudaError_t LaunchSlice(DevType t, const void* x, ActShape xs, void* y, ActShape ys, int c0, int h0,
                        int w0, cudaStream_t st) {
  const std::size_t n = ys.elements();
  if (n == 0) return cudaSuccess;
  const int lanes =
      t == DevType::kF16 && c0 % kLanes == 0 && xs.cp % kLanes == 0 && ys.cp % kLanes == 0 ? kLanes
                                                                                           : 1;
  return WithIndex(std::max(xs.elements(), n), [&](auto index) {
    using I = decltype(index);
    if (t == DevType::kF16) {
      Slice<__half, I><<<Blocks(n / lanes), kThreads, 0, st>>>(As<__half>(x), xs, As<__half>(y), ys,
                                                               c0, h0, w0, lanes);
    } else {
      Slice<float, I>
          <<<Blocks(n), kThreads, 0, st>>>(As<float>(x), xs, As<float>(y), ys, c0, h0, w0, 1);
    }
    return cudaGetLastError();
  });
}

cudaError_t LaunchConcatCopy(DevType t, const void* x, ActShape xs, void* y, ActShape ys,
                             int c_offset, cudaStream_t st) {
  const std::size_t n = static_cast<std::size_t>(xs.n) * xs.h * xs.w * xs.c;
  if (n == 0) return cudaSuccess;
  return WithIndex(std::max(xs.elements(), ys.elements()), [&](auto index) {
    using I = decltype(index);
    if (t == DevType::kF16) {
      ConcatCopy<__half, I>
          <<<Blocks(n), kThreads, 0, st>>>(As<__half>(x), xs, As<__half>(y), ys, c_offset);
    } else {
      ConcatCopy<float, I>
          <<<Blocks(n), kThreads, 0, st>>>(As<float>(x), xs, As<float>(y), ys, c_offset);
    }
    return cudaGetLastError();
  });
}

cudaError_t LaunchSoftmax(DevType t, const void* x, void* y, ActShape s, cudaStream_t st) {
  const std::size_t n = static_cast<std::size_t>(s.n) * s.h * s.w;
  if (n == 0) return cudaSuccess;
  return WithIndex(s.elements(), [&](auto index) {
    using I = decltype(index);
    if (t == DevType::kF16) {
      Softmax<__half, I><<<Blocks(n), kThreads, 0, st>>>(As<__half>(x), As<__half>(y), s);
    } else {
      Softmax<float, I><<<Blocks(n), kThreads, 0, st>>>(As<float>(x), As<float>(y), s);
    }
    return cudaGetLastError();
  });
}

cudaError_t LaunchBiasActivation(DevType t, void* y, const void* bias, ActShape s, int act,
                                 cudaStream_t st) {
  const std::size_t n = s.elements();
  if (n == 0) return cudaSuccess;
  return WithIndex(n, [&](auto index) {
    using I = decltype(index);
    if (t == DevType::kF16) {
      BiasActivationF16<I>
          <<<Blocks(n / kLanes), kThreads, 0, st>>>(As<__half>(y), As<__half>(bias), s, act);
    } else {
      BiasActivationF32<I><<<Blocks(n), kThreads, 0, st>>>(As<float>(y), As<float>(bias), s, act);
    }
    return cudaGetLastError();
  });
}

cudaError_t LaunchNarrowDeconv(DevType t, const void* x, ActShape xs, const void* w,
                               const void* bias, void* y, ActShape ys, int kh, int kw, int sh,
                               int sw, int pt, int pl, int act, cudaStream_t st) {
  if (xs.c > kMaxNarrowChannels || ys.cp > kMaxNarrowChannels || sh < 1 || sw < 1 || pt < 0 ||
      pl < 0) {
    return cudaErrorInvalidValue;
  }
  const std::size_t n = static_cast<std::size_t>(ys.n) * ys.h * ys.w;
  if (n == 0) return cudaSuccess;
  return WithIndex(std::max(xs.elements(), ys.elements()), [&](auto index) {
    using I = decltype(index);
    if (t == DevType::kF16) {
      NarrowDeconv<__half, I><<<Blocks(n), kThreads, 0, st>>>(As<__half>(x), xs, As<__half>(w),
                                                              As<__half>(bias), As<__half>(y), ys,
                                                              kh, kw, sh, sw, pt, pl, act);
    } else {
      NarrowDeconv<float, I><<<Blocks(n), kThreads, 0, st>>>(As<float>(x), xs, As<float>(w),
                                                             As<float>(bias), As<float>(y), ys, kh,
                                                             kw, sh, sw, pt, pl, act);
    }
    return cudaGetLastError();
  });
}

}  // namespace dog::engine::cuda
