// The frame-path kernels against the host implementation, and the session's device timing
// (GPU; skips without a device).
#include <cuda_fp16.h>
#include <cuda_runtime.h>

#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "core/engine/cuda/cuda_backend.h"
#include "core/engine/cuda/cuda_resources.h"
#include "core/engine/cuda/kernels.h"
#include "core/engine/onnx_import.h"
#include "core/grid/encoding.h"
#include "core/grid/grid.h"
#include "core/grid/plane_codec.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/core/engine/npy.h"

namespace dog::engine::cuda {
namespace {

TEST(CudaKernelsTest, EncodingIsBitIdenticalToTheHost) {
  if (!CudaDeviceVisible()) GTEST_SKIP() << "no CUDA device visible";
  const int rows = 37, cols = 53;
  Grid g = *Grid::Create(GridGeometry{rows, cols, 0.15f, 0, 0});
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 1.0f), v(-30.0f, 30.0f), var(0.0f, 9.0f);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const float occ = u(rng);
      g.at(Channel::kOccMass, r, c) = occ;
      g.at(Channel::kFreeMass, r, c) = u(rng) * (1 - occ);
      g.at(Channel::kVelX, r, c) = v(rng);
      g.at(Channel::kVelY, r, c) = v(rng);
      const float a = (r + c) % 7 == 0 ? 0.0f : var(rng), b = var(rng);  // some singular
      g.at(Channel::kVarVx, r, c) = a;
      g.at(Channel::kVarVy, r, c) = b;
      g.at(Channel::kCovVxy, r, c) =
          (r % 5 == 0 ? 1.0f : 0.9f) * std::sqrt(a * b) * (2 * u(rng) - 1);
    }
  }
  const std::size_t cells = g.cell_count();
  std::vector<float> planes(7 * cells);
  for (int ch = 0; ch < 7; ++ch) {
    std::memcpy(planes.data() + ch * cells, g.plane(static_cast<Channel>(ch)).data(), cells * 4);
  }
  float *d_planes = nullptr, *d_out = nullptr;
  ASSERT_EQ(cudaMalloc(&d_planes, planes.size() * 4), cudaSuccess);
  ASSERT_EQ(cudaMalloc(&d_out, 3 * cells * 4), cudaSuccess);
  ASSERT_EQ(cudaMemcpy(d_planes, planes.data(), planes.size() * 4, cudaMemcpyHostToDevice),
            cudaSuccess);
  for (int combination = 1; combination <= 5; ++combination) {
    for (bool q : {false, true}) {
      SCOPED_TRACE(::testing::Message() << "combination " << combination << " 8bit " << q);
      const InputEncoding enc{combination, 10.0f, q};
      std::vector<float> host(3 * cells), device(3 * cells);
      ASSERT_TRUE(EncodeInput(g, enc, host).ok());
      EncodeParams p;
      p.combination = combination;
      p.range_t = 10.0f;
      p.discretize = q;
      ASSERT_EQ(LaunchEncodePlanarF32(d_planes, rows, cols, p, d_out, nullptr), cudaSuccess);
      ASSERT_EQ(cudaMemcpy(device.data(), d_out, device.size() * 4, cudaMemcpyDeviceToHost),
                cudaSuccess);
      int differ = 0;
      for (std::size_t i = 0; i < host.size(); ++i) differ += host[i] != device[i];
      EXPECT_EQ(differ, 0);
    }
  }
  cudaFree(d_planes);
  cudaFree(d_out);
}

// ConvTranspose by its ONNX definition (every input pixel scatters kernel x its value), double
// accumulation; x [n][h][w][cin], w [cin][kh][kw][cout] unpadded.
std::vector<double> ReferenceDeconv(const std::vector<float>& x, int n, int h, int w, int cin,
                                    const std::vector<float>& k, int kh, int kw, int cout,
                                    const std::vector<float>& bias, int stride, int pad, int oh,
                                    int ow) {
  std::vector<double> y(static_cast<std::size_t>(n) * oh * ow * cout);
  for (int b = 0; b < n; ++b) {
    for (int yy = 0; yy < oh; ++yy) {
      for (int xx = 0; xx < ow; ++xx) {
        for (int co = 0; co < cout; ++co) y[((b * oh + yy) * ow + xx) * cout + co] = bias[co];
      }
    }
    for (int iy = 0; iy < h; ++iy) {
      for (int ix = 0; ix < w; ++ix) {
        for (int ci = 0; ci < cin; ++ci) {
          for (int ky = 0; ky < kh; ++ky) {
            for (int kx = 0; kx < kw; ++kx) {
              const int oy = iy * stride - pad + ky, ox = ix * stride - pad + kx;
              if (oy < 0 || oy >= oh || ox < 0 || ox >= ow) continue;
              for (int co = 0; co < cout; ++co) {
                y[((b * oh + oy) * ow + ox) * cout + co] +=
                    static_cast<double>(x[((b * h + iy) * w + ix) * cin + ci]) *
                    k[((ci * kh + ky) * kw + kx) * cout + co];
              }
            }
          }
        }
      }
    }
  }
  return y;
}

// Packs an unpadded NHWC tensor into `cp` channels (zeros past c) of float32 or fp16 bytes.
std::vector<unsigned char> Pack(const std::vector<float>& v, std::size_t pixels, int c, int cp,
                                DevType t) {
  const std::size_t size = t == DevType::kF16 ? 2 : 4;
  std::vector<unsigned char> out(pixels * cp * size, 0);
  for (std::size_t p = 0; p < pixels; ++p) {
    for (int ch = 0; ch < c; ++ch) {
      const float f = v[p * c + ch];
      if (t == DevType::kF16) {
        const __half hv = __float2half_rn(f);
        std::memcpy(&out[(p * cp + ch) * 2], &hv, 2);
      } else {
        std::memcpy(&out[(p * cp + ch) * 4], &f, 4);
      }
    }
  }
  return out;
}

// The device decoder of uploaded wire planes gives DecodePlane's floats bit for bit: every UINT8
// byte under random maps, every FLOAT16 pattern that is not NaN, and FLOAT32 copied through.
TEST(CudaKernelsTest, DecodePlanesIsBitIdenticalToTheHost) {
  if (!CudaDeviceVisible()) GTEST_SKIP() << "no CUDA device visible";
  constexpr std::size_t kCells = 65536;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f), exponent(-20.0f, 20.0f);
  std::vector<WirePlaneDesc> descs;
  std::string raw;
  std::vector<float> want;
  auto add_plane = [&](PlaneDtype dtype, float scale, float offset, std::string bytes) {
    WirePlaneDesc d;
    d.byte_offset = raw.size();
    d.dtype = static_cast<int>(dtype);
    d.scale = scale;
    d.offset = offset;
    descs.push_back(d);
    std::vector<float> host(kCells);
    ASSERT_TRUE(DecodePlane(WirePlaneView{dtype, bytes, scale, offset}, "p", host).ok());
    want.insert(want.end(), host.begin(), host.end());
    bytes.resize((bytes.size() + 15) / 16 * 16);
    raw += bytes;
  };
  for (int k = 0; k < 8; ++k) {
    std::string bytes(kCells, '\0');
    for (std::size_t i = 0; i < kCells; ++i) bytes[i] = static_cast<char>(i % 256);
    const float scale = std::abs(unit(rng)) * std::exp2(exponent(rng)) + 1e-20f;
    add_plane(PlaneDtype::kUint8, scale, unit(rng) * std::exp2(exponent(rng)), bytes);
  }
  {
    std::string bytes(2 * kCells, '\0');
    for (std::size_t i = 0; i < kCells; ++i) {
      uint16_t h = static_cast<uint16_t>(i);
      if ((h & 0x7c00u) == 0x7c00u && (h & 0x3ffu) != 0) h = 0x3c00u;  // NaN -> 1.0
      std::memcpy(&bytes[2 * i], &h, 2);
    }
    add_plane(PlaneDtype::kFloat16, 1.0f, 0.0f, bytes);
  }
  {
    std::vector<float> values(kCells);
    for (float& v : values) v = unit(rng) * std::exp2(exponent(rng));
    add_plane(PlaneDtype::kFloat32, 1.0f, 0.0f,
              std::string(reinterpret_cast<const char*>(values.data()), kCells * 4));
  }
  DeviceBuffer d_descs, d_raw, d_out;
  ASSERT_TRUE(DeviceBuffer::Allocate(descs.size() * sizeof(WirePlaneDesc), d_descs).ok());
  ASSERT_TRUE(DeviceBuffer::Allocate(raw.size(), d_raw).ok());
  ASSERT_TRUE(DeviceBuffer::Allocate(want.size() * 4, d_out).ok());
  ASSERT_EQ(cudaMemcpy(d_descs.get(), descs.data(), descs.size() * sizeof(WirePlaneDesc),
                       cudaMemcpyHostToDevice),
            cudaSuccess);
  ASSERT_EQ(cudaMemcpy(d_raw.get(), raw.data(), raw.size(), cudaMemcpyHostToDevice), cudaSuccess);
  ASSERT_EQ(LaunchDecodePlanes(static_cast<const WirePlaneDesc*>(d_descs.get()),
                               static_cast<int>(descs.size()),
                               static_cast<const unsigned char*>(d_raw.get()), kCells,
                               static_cast<float*>(d_out.get()), nullptr),
            cudaSuccess);
  std::vector<float> got(want.size());
  ASSERT_EQ(cudaMemcpy(got.data(), d_out.get(), got.size() * 4, cudaMemcpyDeviceToHost),
            cudaSuccess);
  std::size_t mismatches = 0, first = 0;
  for (std::size_t i = 0; i < want.size(); ++i) {
    if (std::memcmp(&got[i], &want[i], 4) != 0 && mismatches++ == 0) first = i;
  }
  EXPECT_EQ(mismatches, 0u) << "first at plane " << first / kCells << " cell " << first % kCells
                            << ": " << got[first] << " vs " << want[first];
}

TEST(CudaKernelsTest, NarrowDeconvolutionMatchesTheOnnxDefinition) {
  if (!CudaDeviceVisible()) GTEST_SKIP() << "no CUDA device visible";
  struct Case {
    int cin, cout, kernel, stride, pad, extra;  // extra: output padding
  };
  // The FCNs' x32 score upsampling (64/32/16), x2 and x8 of the skip nets, and odd shapes.
  const Case cases[] = {{2, 2, 64, 32, 16, 0},
                        {2, 2, 4, 2, 1, 0},
                        {3, 5, 16, 8, 4, 0},
                        {1, 1, 5, 3, 1, 2},
                        {16, 16, 3, 1, 1, 0}};
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (const DevType t : {DevType::kF32, DevType::kF16}) {
    for (const Case& k : cases) {
      SCOPED_TRACE(::testing::Message() << (t == DevType::kF16 ? "fp16" : "fp32") << " cin "
                                        << k.cin << " cout " << k.cout << " kernel " << k.kernel
                                        << " stride " << k.stride << " pad " << k.pad);
      const int n = 2, h = 5, w = 4;
      const int oh = (h - 1) * k.stride - 2 * k.pad + k.kernel + k.extra;
      const int ow = (w - 1) * k.stride - 2 * k.pad + k.kernel + k.extra;
      const int cip = t == DevType::kF16 ? (k.cin + 7) / 8 * 8 : k.cin;
      const int cop = t == DevType::kF16 ? (k.cout + 7) / 8 * 8 : k.cout;
      std::vector<float> x(n * h * w * k.cin), wt(k.cin * k.kernel * k.kernel * k.cout),
          bias(k.cout);
      for (float& v : x) v = u(rng);
      for (float& v : wt) v = u(rng);
      for (float& v : bias) v = u(rng);
      const std::vector<double> ref = ReferenceDeconv(x, n, h, w, k.cin, wt, k.kernel, k.kernel,
                                                      k.cout, bias, k.stride, k.pad, oh, ow);
      const auto hx = Pack(x, n * h * w, k.cin, cip, t);
      const auto hw = Pack(wt, k.cin * k.kernel * k.kernel, k.cout, cop, t);
      const auto hb = Pack(bias, 1, k.cout, cop, t);
      const std::size_t size = t == DevType::kF16 ? 2 : 4;
      const std::size_t y_bytes = static_cast<std::size_t>(n) * oh * ow * cop * size;
      DeviceBuffer dx, dw, db, dy;
      ASSERT_TRUE(DeviceBuffer::Allocate(hx.size(), dx).ok());
      ASSERT_TRUE(DeviceBuffer::Allocate(hw.size(), dw).ok());
      ASSERT_TRUE(DeviceBuffer::Allocate(hb.size(), db).ok());
      ASSERT_TRUE(DeviceBuffer::Allocate(y_bytes, dy).ok());
      ASSERT_EQ(cudaMemcpy(dx.get(), hx.data(), hx.size(), cudaMemcpyHostToDevice), cudaSuccess);
      ASSERT_EQ(cudaMemcpy(dw.get(), hw.data(), hw.size(), cudaMemcpyHostToDevice), cudaSuccess);
      ASSERT_EQ(cudaMemcpy(db.get(), hb.data(), hb.size(), cudaMemcpyHostToDevice), cudaSuccess);
      ASSERT_EQ(cudaMemset(dy.get(), 0x7f, y_bytes), cudaSuccess);  // poison: every cell written
      ASSERT_EQ(LaunchNarrowDeconv(t, dx.get(), ActShape{n, h, w, k.cin, cip}, dw.get(), db.get(),
                                   dy.get(), ActShape{n, oh, ow, k.cout, cop}, k.kernel, k.kernel,
                                   k.stride, k.stride, k.pad, k.pad, /*act=*/0, nullptr),
                cudaSuccess);
      std::vector<unsigned char> hy(y_bytes);
      ASSERT_EQ(cudaMemcpy(hy.data(), dy.get(), y_bytes, cudaMemcpyDeviceToHost), cudaSuccess);
      double err = 0, norm = 0;
      int nonzero_padding = 0;
      for (std::size_t p = 0; p < static_cast<std::size_t>(n) * oh * ow; ++p) {
        for (int co = 0; co < cop; ++co) {
          float got;
          if (t == DevType::kF16) {
            __half hv;
            std::memcpy(&hv, &hy[(p * cop + co) * 2], 2);
            got = __half2float(hv);
          } else {
            std::memcpy(&got, &hy[(p * cop + co) * 4], 4);
          }
          if (co >= k.cout) {
            nonzero_padding += got != 0.0f;
            continue;
          }
          const double want = ref[p * k.cout + co];
          err += (got - want) * (got - want);
          norm += want * want;
        }
      }
      EXPECT_EQ(nonzero_padding, 0);
      EXPECT_LT(std::sqrt(err / norm), t == DevType::kF16 ? 2e-3 : 1e-6);
    }
  }
}

TEST(CudaSessionTest, TimesEveryNodeOnTheDevice) {
  if (!CudaDeviceVisible()) GTEST_SKIP() << "no CUDA device visible";
  auto imported = ImportOnnxFile(testing::FixturePath("vgg_fcn8s_orient/model.onnx"));
  ASSERT_TRUE(imported.ok()) << imported.status();
  auto backend = CreateCudaBackend();
  ASSERT_TRUE(backend.ok()) << backend.status();
  auto model = (*backend)->Load(*imported, LoadOptions{Precision::kFp16, 2, 0});
  ASSERT_TRUE(model.ok()) << model.status();
  auto session = *(*model)->CreateSession();
  for (int batch : {1, 2}) {
    auto times = session->TimeOnDevice(batch, 3);
    ASSERT_TRUE(times.ok()) << times.status();
    ASSERT_EQ(times->nodes.size(), imported->graph.nodes.size());
    double sum = 0;
    for (std::size_t i = 0; i < times->nodes.size(); ++i) {
      EXPECT_EQ(times->nodes[i].name, imported->graph.nodes[i].name);
      EXPECT_GT(times->nodes[i].ms, 0.0) << times->nodes[i].name;
      sum += times->nodes[i].ms;
    }
    EXPECT_GT(times->engine_ms, 0.0);
    EXPECT_GT(times->frame_ms, 0.0);
    EXPECT_GT(times->upload_ms, 0.0);
    EXPECT_GT(times->download_ms, 0.0);
    // The captured graph runs the same kernels with no launch gaps; it cannot take many times
    // longer than the nodes one by one.
    EXPECT_LT(times->engine_ms, 3 * sum + 0.05);
  }
  EXPECT_EQ(session->TimeOnDevice(3, 1).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(session->TimeOnDevice(1, 0).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace dog::engine::cuda
