// Host kernels of the cpu backend: the two-channel tail of the FCNs, where oneDNN's kernels,
// built for wide channel axes, are slow (docs/performance.md, "Where the time went").
//
// Every function runs on the calling thread's OpenMP team (the same team oneDNN uses: its thread
// count is the calling thread's omp_get_max_threads()) and uses the widest vector instruction set
// the CPU has (AVX-512, AVX2, else SSE2; chosen when the program starts,
// core/grid/vector_clones.h). Planar f32 tensors, no aliasing between inputs and outputs.
// Thread-safe: they touch only their arguments.
#ifndef DOG_CORE_ENGINE_CPU_HOST_KERNELS_H_
#define DOG_CORE_ENGINE_CPU_HOST_KERNELS_H_

#include <cstddef>
#include <span>

#include "core/engine/graph.h"

namespace dog::engine::cpu {

// exp(x) with x clamped to [-103, 0] (NaN counts as -103): relative error below 3e-7 wherever
// the result is a normal float, graded into the subnormals below. Exposed for tests.
float ExpNonPositive(float x);

// Softmax over two channels: x holds `batch` samples of [2][cells], y receives the same shape.
// With d = x0 - x1 and e = exp(-|d|), the larger class gets 1 / (1 + e) and the other e / (1 + e):
// accurate to a few float roundings and never overflowing. A NaN logit gives NaN for both.
void TwoClassSoftmax(const float* x, float* y, std::ptrdiff_t batch, std::ptrdiff_t cells);

// ConvTranspose of a few channels (group 1, no dilation), weights in ONNX order
// [cin][cout][kh][kw], bias per output channel, then `activation`. x is [batch][cin][ih][iw], y is
// [batch][cout][oh][ow]; every input value is scattered through its kernel, output rows contiguous.
struct NarrowDeconvShape {
  std::ptrdiff_t batch, cin, ih, iw, cout, oh, ow;
  int kh, kw, sh, sw, pt, pl;
};
void NarrowDeconvolution(const NarrowDeconvShape& s, std::span<const float> weights,
                         std::span<const float> bias, Activation activation, const float* x,
                         float* y);

}  // namespace dog::engine::cpu

#endif  // DOG_CORE_ENGINE_CPU_HOST_KERNELS_H_
