// The frame-path kernels against the host implementation, and the session's device timing
// (GPU; skips without a device).
#include <cuda_runtime.h>

#include <cstring>
#include <random>
#include <vector>

#include "core/engine/cuda/cuda_backend.h"
#include "core/engine/cuda/kernels.h"
#include "core/engine/onnx_import.h"
#include "core/grid/encoding.h"
#include "core/grid/grid.h"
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
