// Host-callable launchers of the cuda backend's own kernels. Activations are NHWC with the
// channel count padded to `cp` (a multiple of 8 for fp16 so that cuDNN uses tensor cores; = c for
// fp32); padded channels always hold 0. Every launcher is asynchronous on `stream` and returns
// the launch status (cudaGetLastError).
#ifndef DOG_CORE_ENGINE_CUDA_KERNELS_H_
#define DOG_CORE_ENGINE_CUDA_KERNELS_H_

#include <cuda_runtime.h>

#include <cstddef>
#include <cstdint>

namespace dog::engine::cuda {

enum class DevType { kF32, kF16 };

#ifdef __CUDACC__
#define DOG_HOST_DEVICE __host__ __device__
#else
#define DOG_HOST_DEVICE
#endif

struct ActShape {
  int n = 0, h = 0, w = 0, c = 0, cp = 0;
  DOG_HOST_DEVICE std::size_t elements() const { return static_cast<std::size_t>(n) * h * w * cp; }
};

// Activation codes shared with graph.h's Activation: 0 none, 1 relu, 2 sigmoid, 3 tanh.
cudaError_t LaunchNchwToNhwc(DevType t, const float* src, void* dst, ActShape s, cudaStream_t st);
cudaError_t LaunchNhwcToNchw(DevType t, const void* src, float* dst, ActShape s, cudaStream_t st);
cudaError_t LaunchMaxPool(DevType t, const void* x, ActShape xs, void* y, ActShape ys, int kh,
                          int kw, int sh, int sw, int pt, int pl, cudaStream_t st);
cudaError_t LaunchAdd(DevType t, const void* a, const void* b, void* y, std::size_t count,
                      cudaStream_t st);
cudaError_t LaunchSlice(DevType t, const void* x, ActShape xs, void* y, ActShape ys, int c0, int h0,
                        int w0, cudaStream_t st);
// Copies x's c channels into y's channels [c_offset, c_offset + c).
cudaError_t LaunchConcatCopy(DevType t, const void* x, ActShape xs, void* y, ActShape ys,
                             int c_offset, cudaStream_t st);
cudaError_t LaunchSoftmax(DevType t, const void* x, void* y, ActShape s, cudaStream_t st);
// y = act(y + bias) in place; bias (length cp, device) may be null.
cudaError_t LaunchBiasActivation(DevType t, void* y, const void* bias, ActShape s, int act,
                                 cudaStream_t st);
// ConvTranspose (group 1, no dilation) for narrow tensors, as the FCNs' score and head
// upsamplings are: y = act(deconv(x, w) + bias), w packed [xs.cp][kh][kw][ys.cp] as in
// cuda_model.h, bias (length ys.cp) may be null. Needs xs.c <= kMaxNarrowChannels and
// ys.cp <= kMaxNarrowChannels (cudaErrorInvalidValue otherwise). Each output pixel gathers the
// taps that reach it, so the cost is ceil(kh/sh) * ceil(kw/sw) * xs.c * ys.c per pixel.
constexpr int kMaxNarrowChannels = 16;
cudaError_t LaunchNarrowDeconv(DevType t, const void* x, ActShape xs, const void* w,
                               const void* bias, void* y, ActShape ys, int kh, int kw, int sh,
                               int sw, int pt, int pl, int act, cudaStream_t st);

// One uploaded input plane of the frame path: its bytes start `byte_offset` bytes into the raw
// area (a multiple of 4) and hold `cells` values of `dtype` (dog::PlaneDtype: 1 FLOAT32,
// 2 FLOAT16, 3 UINT8 with value = offset + scale * q), little-endian.
struct WirePlaneDesc {
  unsigned long long byte_offset = 0;
  int dtype = 1;
  float scale = 1.0f;
  float offset = 0.0f;
  int unused = 0;
};
// Decodes `count` planes of `cells` values each into float32, plane k (described by descs[k],
// device memory) into planes + k * cells, exactly as core/grid DecodePlane does on the host.
cudaError_t LaunchDecodePlanes(const WirePlaneDesc* descs, int count, const unsigned char* raw,
                               std::size_t cells, float* planes, cudaStream_t st);

// Frame path. `planes` is n x 7 x rows x cols float32 (the grid channels in Channel order).
struct EncodeParams {
  int combination = 1;
  float range_t = 10.0f;
  bool discretize = true;
  float pad[3] = {0, 0, 0};  // value of cells outside the grid
};
cudaError_t LaunchEncode(DevType t, const float* planes, int rows, int cols, EncodeParams p,
                         void* dst, ActShape ds, cudaStream_t st);

// Crop, softmax (when !scores_are_probabilities), refinement, labels and angle for n frames.
// thresholds (device): [0] occupancy, [1] decision. Outputs n x rows x cols each; sin/cos and
// angle may be null.
struct PostprocessArgs {
  const void* scores = nullptr;
  ActShape scores_shape;
  bool scores_are_probabilities = true;
  int dynamic_class = 1;
  const void* sin = nullptr;
  const void* cos = nullptr;
  ActShape head_shape;
  const float* planes = nullptr;
  int rows = 0, cols = 0;
  const float* thresholds = nullptr;
  float* probability = nullptr;
  // P(dynamic) as the UINT8 plane of the answer, bit for bit core/grid's EncodePlane with
  // scale `uint8_scale` and offset 0.
  uint8_t* probability_uint8 = nullptr;
  float uint8_scale = 1.0f;
  float* angle = nullptr;
  uint8_t* labels = nullptr;
};
cudaError_t LaunchPostprocess(DevType t, const PostprocessArgs& a, cudaStream_t st);

// The device encoding of one cell, for tests (fills out[3] for every cell of planes, n = 1,
// as planar float32 3 x rows x cols).
cudaError_t LaunchEncodePlanarF32(const float* planes, int rows, int cols, EncodeParams p,
                                  float* out, cudaStream_t st);

}  // namespace dog::engine::cuda

#endif  // DOG_CORE_ENGINE_CUDA_KERNELS_H_
