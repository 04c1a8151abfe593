#include "core/engine/cpu/host_kernels.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

#include "core/grid/vector_clones.h"

namespace dog::engine::cpu {
namespace {

// Cephes' expf: n = round(x / ln 2), r = x - n ln 2 in two parts, a degree-6 polynomial for e^r,
// then 2^n applied as two factors of at least 2^-75 each so that results in the subnormal range
// are graded instead of flushed. Branch-free, so the callers' loops vectorise.
[[gnu::always_inline]] inline float ExpNonPositiveInline(float x) {
  x = x > -103.0f ? x : -103.0f;  // NaN becomes -103 too: no undefined float-to-int conversion
  x = x < 0.0f ? x : 0.0f;
  // Round to nearest for t <= 0: truncation of t - 0.5 (vectorises without SSE4.1's roundps).
  const int32_t n = static_cast<int32_t>(x * 1.44269504088896341f - 0.5f);
  const float fn = static_cast<float>(n);
  const float r = (x - fn * 0.693359375f) - fn * -2.12194440e-4f;
  float p = 1.9875691500e-4f;
  p = p * r + 1.3981999507e-3f;
  p = p * r + 8.3334519073e-3f;
  p = p * r + 4.1665795894e-2f;
  p = p * r + 1.6666665459e-1f;
  p = p * r + 5.0000001201e-1f;
  p = p * r * r + r + 1.0f;
  const int32_t n1 = n >> 1;  // floor(n / 2) >= -75: both factors are normal floats
  const int32_t n2 = n - n1;
  const float s1 = std::bit_cast<float>((n1 + 127) << 23);
  const float s2 = std::bit_cast<float>((n2 + 127) << 23);
  return p * s1 * s2;
}

DOG_VECTOR_CLONES void SoftmaxSpan(const float* x0, const float* x1, float* y0, float* y1,
                                   std::ptrdiff_t n) {
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const float d = x0[i] - x1[i];
    const float e = ExpNonPositiveInline(-std::fabs(d));
    const float big = 1.0f / (1.0f + e);
    const float small = e * big;
    const bool first = d >= 0;
    float p0 = first ? big : small;
    float p1 = first ? small : big;
    const bool nan = d != d;  // a NaN logit gives NaN probabilities, as std::exp would
    p0 = nan ? d : p0;
    p1 = nan ? d : p1;
    y0[i] = p0;
    y1[i] = p1;
  }
}

// One output plane of a narrow deconvolution: bias, every input channel scattered through its
// kernel, activation.
DOG_VECTOR_CLONES void DeconvPlane(const NarrowDeconvShape& s, const float* weights, float bias,
                                   Activation activation, const float* x, float* y,
                                   std::ptrdiff_t co) {
  const std::ptrdiff_t plane = s.oh * s.ow;
  std::fill(y, y + plane, bias);
  for (std::ptrdiff_t ci = 0; ci < s.cin; ++ci) {
    const float* xc = x + ci * s.ih * s.iw;
    const float* wk = weights + (ci * s.cout + co) * s.kh * s.kw;
    for (std::ptrdiff_t iy = 0; iy < s.ih; ++iy) {
      const std::ptrdiff_t oy0 = iy * s.sh - s.pt;
      const int ky0 = static_cast<int>(std::max<std::ptrdiff_t>(0, -oy0));
      const int ky1 = static_cast<int>(std::min<std::ptrdiff_t>(s.kh, s.oh - oy0));
      for (std::ptrdiff_t ix = 0; ix < s.iw; ++ix) {
        const float v = xc[iy * s.iw + ix];
        const std::ptrdiff_t ox0 = ix * s.sw - s.pl;
        const int kx0 = static_cast<int>(std::max<std::ptrdiff_t>(0, -ox0));
        const int kx1 = static_cast<int>(std::min<std::ptrdiff_t>(s.kw, s.ow - ox0));
        if (kx1 <= kx0) continue;  // every tap of this column falls outside the output
        for (int ky = ky0; ky < ky1; ++ky) {
          float* row = y + (oy0 + ky) * s.ow + ox0 + kx0;
          const float* wr = wk + ky * s.kw + kx0;
          for (int kx = 0; kx < kx1 - kx0; ++kx) row[kx] += v * wr[kx];
        }
      }
    }
  }
  switch (activation) {
    case Activation::kNone:
      break;
    case Activation::kRelu:
      for (std::ptrdiff_t i = 0; i < plane; ++i) y[i] = std::max(y[i], 0.0f);
      break;
    case Activation::kSigmoid:
      for (std::ptrdiff_t i = 0; i < plane; ++i) y[i] = 1.0f / (1.0f + std::exp(-y[i]));
      break;
    case Activation::kTanh:
      for (std::ptrdiff_t i = 0; i < plane; ++i) y[i] = std::tanh(y[i]);
      break;
  }
}

}  // namespace

float ExpNonPositive(float x) { return ExpNonPositiveInline(x); }

void TwoClassSoftmax(const float* x, float* y, std::ptrdiff_t batch, std::ptrdiff_t cells) {
  // Chunks of 16 Ki cells (128 KiB of input): enough work per chunk to amortise the scheduling,
  // enough chunks to keep every thread busy.
  constexpr std::ptrdiff_t kChunk = 16384;
  const std::ptrdiff_t per_sample = (cells + kChunk - 1) / kChunk;
  const std::ptrdiff_t chunks = batch * per_sample;
#pragma omp parallel for schedule(static) if (chunks > 1)
  for (std::ptrdiff_t c = 0; c < chunks; ++c) {
    const std::ptrdiff_t n = c / per_sample, begin = (c % per_sample) * kChunk;
    const std::ptrdiff_t len = std::min(kChunk, cells - begin);
    const float* x0 = x + n * 2 * cells + begin;
    float* y0 = y + n * 2 * cells + begin;
    SoftmaxSpan(x0, x0 + cells, y0, y0 + cells, len);
  }
}

void NarrowDeconvolution(const NarrowDeconvShape& s, std::span<const float> weights,
                         std::span<const float> bias, Activation activation, const float* x,
                         float* y) {
  const std::ptrdiff_t planes = s.batch * s.cout;
#pragma omp parallel for schedule(static) if (planes > 1)
  for (std::ptrdiff_t p = 0; p < planes; ++p) {
    const std::ptrdiff_t n = p / s.cout, co = p % s.cout;
    DeconvPlane(s, weights.data(), bias[co], activation, x + n * s.cin * s.ih * s.iw,
                y + p * s.oh * s.ow, co);
  }
}

}  // namespace dog::engine::cpu
