// Frame-path kernels: input encoding (bit-identical to core/grid/encoding.cc: this file is
// compiled with --fmad=false so no multiply-add is contracted, and every operation is the same
// IEEE operation in the same order) and postprocessing (crop, softmax, refinement, labels,
// angle).
#include <cuda_fp16.h>

#include <algorithm>
#include <cfloat>
#include <cstdint>

#include "core/engine/cuda/kernels.h"

namespace dog::engine::cuda {
namespace {

constexpr int kThreads = 256;
constexpr float kSingular = 1e-9f;  // core/grid/derived.h kSingularDeterminant

__device__ __forceinline__ float Load(const float* p, std::size_t i) { return p[i]; }
__device__ __forceinline__ float Load(const __half* p, std::size_t i) { return __half2float(p[i]); }
__device__ __forceinline__ void Store(float* p, std::size_t i, float v) { p[i] = v; }
__device__ __forceinline__ void Store(__half* p, std::size_t i, float v) {
  p[i] = __float2half_rn(v);
}

__device__ float Clamp(float x, float lo, float hi) { return fminf(fmaxf(x, lo), hi); }
__device__ float Quantize8(float x) { return rintf(x * 255.0f) / 255.0f; }
// core/grid's EncodeUint8 with offset 0: p / scale (IEEE division), clamped to [0, 255] by
// compare-selects (NaN -> 0), rounded half to even.
__device__ uint8_t QuantizeUint8(float p, float scale) {
  const float x = __fdiv_rn(__fsub_rn(p, 0.0f), scale);
  const float above = x > 0.0f ? x : 0.0f;
  const float q = above < 255.0f ? above : 255.0f;
  return static_cast<uint8_t>(__float2int_rn(q));
}
__device__ float Pignistic(float occ, float free_mass) {
  return occ + 0.5f * (1.0f - occ - free_mass);
}
__device__ float NormalizedVelocity(float v, float var) {
  if (!(var > 0.0f)) return 0.0f;
  return v / sqrtf(var);
}
__device__ float MahalanobisSquared(float vx, float vy, float var_vx, float var_vy, float cov) {
  if (!(var_vx > 0.0f) || !(var_vy > 0.0f)) return 0.0f;
  const double a = var_vx, b = var_vy, c = cov;
  const double ab = a * b;
  const double det = ab - c * c;
  if (!(det > static_cast<double>(kSingular) * fmax(ab, DBL_MIN))) return 0.0f;
  const double x = vx, y = vy;
  const double q = b * x * x - 2.0 * c * x * y + a * y * y;
  if (!(q > 0.0)) return 0.0f;
  return static_cast<float>(fmin(q / det, static_cast<double>(FLT_MAX)));
}

__device__ void EncodeCell(const float* planes, std::size_t cells, std::size_t i,
                           const EncodeParams& p, float out[3]) {
  const float occ = planes[i], free_mass = planes[cells + i], vx = planes[2 * cells + i],
              vy = planes[3 * cells + i], var_vx = planes[4 * cells + i],
              var_vy = planes[5 * cells + i], cov = planes[6 * cells + i];
  float b, g, r;
  if (p.combination == 3) {
    b = 0.5f + 0.5f * occ;
  } else {
    b = Pignistic(occ, free_mass);
  }
  if (p.combination == 1) {
    g = vx;
    r = vy;
  } else if (p.combination == 2 || p.combination == 3) {
    g = NormalizedVelocity(vx, var_vx);
    r = NormalizedVelocity(vy, var_vy);
  } else {
    g = sqrtf(vx * vx + vy * vy);
    if (p.combination == 4) {
      r = var_vx + 2.0f * cov + var_vy;
    } else {
      r = sqrtf(MahalanobisSquared(vx, vy, var_vx, var_vy, cov));
    }
  }
  const float t = p.range_t, two_t = 2.0f * t;
  b = Clamp(b, 0.0f, 1.0f);
  g = (Clamp(g, -t, t) + t) / two_t;
  r = (Clamp(r, -t, t) + t) / two_t;
  if (p.discretize) {
    b = Quantize8(b);
    g = Quantize8(g);
    r = Quantize8(r);
  }
  out[0] = b;
  out[1] = g;
  out[2] = r;
}

// One thread per padded pixel; writes all cp channels (zeros past 3).
template <typename T>
__global__ void Encode(const float* planes, int rows, int cols, EncodeParams p, T* dst,
                       ActShape ds) {
  const std::size_t pixels = static_cast<std::size_t>(ds.n) * ds.h * ds.w;
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i >= pixels) return;
  const int w = static_cast<int>(i % ds.w);
  const int h = static_cast<int>((i / ds.w) % ds.h);
  const int n = static_cast<int>(i / (static_cast<std::size_t>(ds.w) * ds.h));
  float v[3] = {p.pad[0], p.pad[1], p.pad[2]};
  if (h < rows && w < cols) {
    const std::size_t cells = static_cast<std::size_t>(rows) * cols;
    EncodeCell(planes + n * 7 * cells, cells, static_cast<std::size_t>(h) * cols + w, p, v);
  }
  for (int c = 0; c < ds.cp; ++c) Store(dst, i * ds.cp + c, c < 3 ? v[c] : 0.0f);
}

__global__ void EncodePlanar(const float* planes, int rows, int cols, EncodeParams p, float* out) {
  const std::size_t cells = static_cast<std::size_t>(rows) * cols;
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i >= cells) return;
  float v[3];
  EncodeCell(planes, cells, i, p, v);
  for (int c = 0; c < 3; ++c) out[c * cells + i] = v[c];
}

template <typename T>
__global__ void Postprocess(PostprocessArgs a) {
  const std::size_t cells = static_cast<std::size_t>(a.rows) * a.cols;
  const std::size_t total = cells * a.scores_shape.n;
  const std::size_t i = blockIdx.x * static_cast<std::size_t>(blockDim.x) + threadIdx.x;
  if (i >= total) return;
  const int n = static_cast<int>(i / cells);
  const std::size_t cell = i % cells;
  const int r = static_cast<int>(cell / a.cols), c = static_cast<int>(cell % a.cols);
  const ActShape& s = a.scores_shape;
  const std::size_t pixel = (static_cast<std::size_t>(n) * s.h + r) * s.w + c;
  const T* scores = static_cast<const T*>(a.scores);
  float p;
  if (a.scores_are_probabilities) {
    p = Load(scores, pixel * s.cp + a.dynamic_class);
  } else {
    float m = -FLT_MAX;
    for (int k = 0; k < s.c; ++k) m = fmaxf(m, Load(scores, pixel * s.cp + k));
    float sum = 0.0f, mine = 0.0f;
    for (int k = 0; k < s.c; ++k) {
      const float e = expf(Load(scores, pixel * s.cp + k) - m);
      sum += e;
      if (k == a.dynamic_class) mine = e;
    }
    p = mine / sum;
  }
  const float* planes = a.planes + static_cast<std::size_t>(n) * 7 * cells;
  const float betp = Pignistic(planes[cell], planes[cells + cell]);
  uint8_t label = 0;  // CellLabel::kFreeOrUnknown
  if (betp >= a.thresholds[0]) label = p >= a.thresholds[1] ? 2 : 1;
  a.probability[i] = p;
  a.probability_uint8[i] = QuantizeUint8(p, a.uint8_scale);
  a.labels[i] = label;
  if (a.angle != nullptr) {
    const ActShape& hs = a.head_shape;
    const std::size_t hp = ((static_cast<std::size_t>(n) * hs.h + r) * hs.w + c) * hs.cp;
    const float sv = Load(static_cast<const T*>(a.sin), hp);
    const float cv = Load(static_cast<const T*>(a.cos), hp);
    const float angle = atan2f(sv, cv);
    a.angle[i] = angle <= -3.14159265358979f ? 3.14159265358979f : angle;
  }
}

unsigned Blocks(std::size_t n) { return static_cast<unsigned>((n + kThreads - 1) / kThreads); }

// Block (x, y): cells of plane y. The UINT8 decode is the product, then the sum, each rounded
// (as core/grid DecodeUint8, built with -ffp-contract=off); FLOAT16 -> float32 is exact.
__global__ void DecodePlanes(const WirePlaneDesc* __restrict__ descs,
                             const unsigned char* __restrict__ raw, std::size_t cells,
                             float* __restrict__ planes) {
  const WirePlaneDesc d = descs[blockIdx.y];
  const unsigned char* src = raw + d.byte_offset;
  float* dst = planes + static_cast<std::size_t>(blockIdx.y) * cells;
  const std::size_t stride = static_cast<std::size_t>(gridDim.x) * blockDim.x;
  for (std::size_t i = static_cast<std::size_t>(blockIdx.x) * blockDim.x + threadIdx.x; i < cells;
       i += stride) {
    float v = 0.0f;
    if (d.dtype == 3) {
      v = __fadd_rn(d.offset, __fmul_rn(d.scale, static_cast<float>(src[i])));
    } else if (d.dtype == 2) {
      v = __half2float(__ushort_as_half(reinterpret_cast<const unsigned short*>(src)[i]));
    } else if (d.dtype == 1) {
      v = reinterpret_cast<const float*>(src)[i];
    }
    dst[i] = v;
  }
}

}  // namespace

cudaError_t LaunchDecodePlanes(const WirePlaneDesc* descs, int count, const unsigned char* raw,
                               std::size_t cells, float* planes, cudaStream_t st) {
  if (count == 0 || cells == 0) return cudaSuccess;
  const std::size_t blocks = std::min<std::size_t>((cells + kThreads - 1) / kThreads, 1024);
  DecodePlanes<<<dim3(static_cast<unsigned>(blocks), static_cast<unsigned>(count)), kThreads, 0,
                 st>>>(descs, raw, cells, planes);
  return cudaGetLastError();
}

cudaError_t LaunchEncode(DevType t, const float* planes, int rows, int cols, EncodeParams p,
                         void* dst, ActShape ds, cudaStream_t st) {
  const std::size_t n = static_cast<std::size_t>(ds.n) * ds.h * ds.w;
  if (n == 0) return cudaSuccess;
  if (t == DevType::kF16) {
    Encode<__half>
        <<<Blocks(n), kThreads, 0, st>>>(planes, rows, cols, p, static_cast<__half*>(dst), ds);
  } else {
    Encode<float>
        <<<Blocks(n), kThreads, 0, st>>>(planes, rows, cols, p, static_cast<float*>(dst), ds);
  }
  return cudaGetLastError();
}

cudaError_t LaunchEncodePlanarF32(const float* planes, int rows, int cols, EncodeParams p,
                                  float* out, cudaStream_t st) {
  const std::size_t n = static_cast<std::size_t>(rows) * cols;
  if (n == 0) return cudaSuccess;
  EncodePlanar<<<Blocks(n), kThreads, 0, st>>>(planes, rows, cols, p, out);
  return cudaGetLastError();
}

cudaError_t LaunchPostprocess(DevType t, const PostprocessArgs& a, cudaStream_t st) {
  const std::size_t n = static_cast<std::size_t>(a.rows) * a.cols * a.scores_shape.n;
  if (n == 0) return cudaSuccess;
  if (t == DevType::kF16) {
    Postprocess<__half><<<Blocks(n), kThreads, 0, st>>>(a);
  } else {
    Postprocess<float><<<Blocks(n), kThreads, 0, st>>>(a);
  }
  return cudaGetLastError();
}

}  // namespace dog::engine::cuda
