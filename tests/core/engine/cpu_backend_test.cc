// cpu backend specifics: argument errors, the bf16 choice, concurrent sessions of one model.
#include <set>
#include <string>
#include <thread>

#include "core/engine/cpu/dnnl_backend.h"
#include "core/engine/onnx_import.h"
#include "core/engine/registry.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/core/engine/npy.h"

namespace dog::engine {
namespace {

using ::testing::HasSubstr;

TEST(CpuBackendTest, RegistryKnowsCpuAndRejectsUnknownNames) {
  auto cpu = CreateBackend("cpu");
  ASSERT_TRUE(cpu.ok());
  const BackendInfo info = (*cpu)->Describe();
  EXPECT_EQ(info.name, "cpu");
  EXPECT_EQ(info.precisions.front(), Precision::kFp32);
  EXPECT_EQ(std::count(info.precisions.begin(), info.precisions.end(), Precision::kBf16),
            cpu::CpuHasNativeBf16() ? 1 : 0);
  auto none = CreateBackend("tpu");
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.status().code(), absl::StatusCode::kNotFound);
}

TEST(CpuBackendTest, RejectsBadArguments) {
  auto imported = ImportOnnxFile(testing::FixturePath("alex_fcn32s/model.onnx"));
  ASSERT_TRUE(imported.ok());
  auto backend = *CreateBackend("cpu");
  EXPECT_FALSE(backend->Load(*imported, LoadOptions{Precision::kFp16, 1, 0}).ok());
  EXPECT_EQ(backend->Describe().device_count, 1);
  const auto other_device = backend->Load(*imported, LoadOptions{Precision::kFp32, 1, 1});
  EXPECT_EQ(other_device.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(other_device.status().message(), HasSubstr("device 1: the cpu backend has one"));
  auto model = backend->Load(*imported, LoadOptions{Precision::kFp32, 2, 0});
  ASSERT_TRUE(model.ok());
  auto session = *(*model)->CreateSession();
  std::vector<float> input(3 * 64 * 96);
  std::vector<Tensor> out;
  EXPECT_THAT(session->Run(input, 3, out).message(), HasSubstr("batch 3"));
  EXPECT_THAT(session->Run(input, 2, out).message(), HasSubstr("expected"));
  EXPECT_TRUE(session->Run(input, 1, out).ok());
  Grid wrong = *Grid::Create(GridGeometry{61, 90, 0.15f, 0, 0});
  const Grid* grids[] = {&wrong};
  std::vector<FrameResult> results;
  EXPECT_THAT(session->RunFrames(grids, FrameOptions{}, results).message(), HasSubstr("61 x 90"));
}

TEST(CpuBackendTest, TimesTheNetworkAndEveryPrimitive) {
  auto imported = ImportOnnxFile(testing::FixturePath("vgg_fcn8s/model.onnx"));
  ASSERT_TRUE(imported.ok());
  auto model = *(*CreateBackend("cpu"))->Load(*imported, LoadOptions{Precision::kFp32, 2, 0});
  auto session = *model->CreateSession();
  auto times = session->TimeOnDevice(2, 2);
  ASSERT_TRUE(times.ok()) << times.status();
  EXPECT_GT(times->engine_ms, 0.0);
  EXPECT_EQ(times->frame_ms, 0.0);
  EXPECT_EQ(times->upload_ms, 0.0);
  // Every graph node runs as a primitive (the crops are views, not primitives); reorders come
  // on top. Each step names its node and the implementation oneDNN chose.
  std::set<std::string> names;
  for (const auto& n : times->nodes) {
    names.insert(n.name);
    EXPECT_GE(n.ms, 0.0) << n.name;
    EXPECT_THAT(n.op, ::testing::MatchesRegex("[a-z]+ .+")) << n.name;
  }
  double sum = 0;
  for (const auto& n : times->nodes) sum += n.ms;
  EXPECT_GT(sum, 0.0);
  for (const Node& n : imported->graph.nodes) {
    if (n.op == OpType::kConv || n.op == OpType::kConvTranspose || n.op == OpType::kMaxPool) {
      EXPECT_TRUE(names.count(n.name)) << n.name << " has no timed step";
    }
  }
  EXPECT_EQ(session->TimeOnDevice(3, 1).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(session->TimeOnDevice(1, 0).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(CpuBackendTest, SessionsOfOneModelRunConcurrently) {
  auto imported = ImportOnnxFile(testing::FixturePath("vgg_fcn8s/model.onnx"));
  ASSERT_TRUE(imported.ok());
  auto model = *(*CreateBackend("cpu"))->Load(*imported, LoadOptions{Precision::kFp32, 1, 0});
  auto input = testing::ReadNpy(testing::FixturePath("input.npy"));
  auto ref = testing::ReadNpy(testing::FixturePath("vgg_fcn8s/scores.npy"));
  ASSERT_TRUE(input.ok() && ref.ok());
  const std::size_t per = input->data.size() / 2, out_per = ref->data.size() / 2;
  std::vector<float> errors(2, 0.0f);
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t) {
    threads.emplace_back([&, t] {
      auto session = *model->CreateSession();
      std::vector<Tensor> out;
      for (int i = 0; i < 5; ++i) {
        if (!session->Run(std::span(input->data).subspan(t * per, per), 1, out).ok()) {
          errors[t] = INFINITY;
          return;
        }
        for (std::size_t k = 0; k < out_per; ++k) {
          errors[t] = std::max(errors[t], std::fabs(out[0].data[k] - ref->data[t * out_per + k]));
        }
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_LT(errors[0], 1e-4f);
  EXPECT_LT(errors[1], 1e-4f);
}

}  // namespace
}  // namespace dog::engine
