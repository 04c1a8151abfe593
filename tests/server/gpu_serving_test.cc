// Serving on the cuda backend (CTest label `gpu`; every test skips when no CUDA device is
// visible): the answers of a cuda model agree with the same model on the cpu backend, batched
// answers are bit-identical to unbatched ones on the GPU as well, and the model reports its
// backend, precision and memory.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/match.h"
#include "client/shared_memory_region.h"
#include "core/engine/cuda/cuda_backend.h"
#include "core/grid/plane_codec.h"
#include "gtest/gtest.h"
#include "tests/server/model_repo.h"
#include "tests/server/server_fixture.h"
#include "wire/grid_codec.h"
#include "wire/response_codec.h"

namespace dog::server::testing {
namespace {

constexpr char kFixture[] = "alex_fcn4s_orient";

std::vector<float> Probability(const v1::InferenceResponse& r) {
  std::vector<float> p(static_cast<std::size_t>(r.rows()) * r.cols());
  const absl::Status s = DecodePlane(wire::ViewOf(r.dynamic_probability()), "p", p);
  EXPECT_TRUE(s.ok()) << s;
  return p;
}

struct SharedGpuServer {
  absl::Status start_status;  // why the suite's server did not start
  ModelRepo repo;
  std::unique_ptr<DogServer> server;
  std::optional<client::DogClient> client;
};

class GpuServingTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!engine::cuda::CudaDeviceVisible()) return;
    shared_ = std::make_unique<SharedGpuServer>();
    ModelSpec on_cpu = Spec("on_cpu", /*max_batch=*/1);
    ModelSpec single = Spec("gpu_single", /*max_batch=*/1);
    ModelSpec batched = Spec("gpu_batched", /*max_batch=*/4, /*max_queue_delay_us=*/1'000'000);
    on_cpu.backend = "cpu";
    single.backend = batched.backend = "cuda";
    for (const char* name : {"on_cpu", "gpu_single", "gpu_batched"}) {
      shared_->repo.Add(name, "1", kFixture);
    }
    ServerConfig config = CnnConfig(shared_->repo, {on_cpu, single, batched});
    config.shared_memory = true;
    auto started = DogServer::Start(config, [](const std::string&) {});
    // Not asserted here: GoogleTest would report the suite's tests as skipped, not failed.
    if (!started.ok()) {
      shared_->start_status = started.status();
      return;
    }
    shared_->server = *std::move(started);
    client::ClientOptions options;
    options.deadline = std::chrono::milliseconds(30000);
    shared_->client.emplace(*client::DogClient::Connect(shared_->server->address(), options));
  }
  static void TearDownTestSuite() { shared_.reset(); }
  void SetUp() override {
    if (!engine::cuda::CudaDeviceVisible()) GTEST_SKIP() << "no CUDA device visible";
    ASSERT_TRUE(shared_->start_status.ok()) << "server start: " << shared_->start_status;
    ASSERT_NE(shared_->server, nullptr);
  }
  client::DogClient& client() { return *shared_->client; }
  static v1::InferenceRequest Request(const std::string& model, uint64_t seed) {
    v1::InferenceRequest request = RequestFor(FixtureGrid(seed));
    request.set_model_name(model);
    request.set_probability_dtype(v1::PLANE_DTYPE_FLOAT32);
    request.set_include_orientation_plane(true);
    return request;
  }

  static std::unique_ptr<SharedGpuServer> shared_;
};
std::unique_ptr<SharedGpuServer> GpuServingTest::shared_;

TEST_F(GpuServingTest, CudaAnswersAgreeWithTheCpuBackend) {
  for (uint64_t seed : {1, 2, 3}) {
    const absl::StatusOr<v1::InferenceResponse> gpu = client().Orient(Request("gpu_single", seed));
    const absl::StatusOr<v1::InferenceResponse> cpu = client().Orient(Request("on_cpu", seed));
    ASSERT_TRUE(gpu.ok()) << gpu.status();
    ASSERT_TRUE(cpu.ok()) << cpu.status();
    const std::vector<float> pg = Probability(*gpu), pc = Probability(*cpu);
    ASSERT_EQ(pg.size(), pc.size());
    float worst = 0;
    for (std::size_t i = 0; i < pg.size(); ++i) worst = std::max(worst, std::fabs(pg[i] - pc[i]));
    // fp16 tensor cores against fp32 oneDNN on a random-weight fixture.
    EXPECT_LE(worst, 0.02f) << "seed " << seed << ": P(dynamic) differs by " << worst;
    const std::vector<uint8_t> lg = *wire::LabelsFromResponse(*gpu);
    const std::vector<uint8_t> lc = *wire::LabelsFromResponse(*cpu);
    int occupied = 0, differ = 0;
    for (std::size_t i = 0; i < lg.size(); ++i) {
      if (lc[i] == 0) {
        EXPECT_EQ(lg[i], 0) << "cell " << i << ": occupancy refinement differs";
        continue;
      }
      ++occupied;
      differ += lg[i] != lc[i];
    }
    ASSERT_GT(occupied, 100);
    // Only cells whose probability lies within the fp16 error of the threshold may flip.
    EXPECT_LE(differ, occupied / 100) << "seed " << seed << ": " << differ << " of " << occupied
                                      << " occupied cells labelled differently";
  }
}

TEST_F(GpuServingTest, BatchedAnswersAreBitIdenticalToUnbatchedOnTheGpu) {
  constexpr int kFrames = 4;
  std::vector<absl::StatusOr<v1::InferenceResponse>> batched(kFrames,
                                                             absl::UnknownError("not run"));
  std::vector<std::thread> threads;
  for (int i = 0; i < kFrames; ++i) {
    threads.emplace_back([&, i] { batched[i] = client().Orient(Request("gpu_batched", 10 + i)); });
  }
  for (std::thread& t : threads) t.join();
  bool any_batched = false;
  for (int i = 0; i < kFrames; ++i) {
    ASSERT_TRUE(batched[i].ok()) << batched[i].status();
    any_batched |= batched[i]->timing().batch_size() > 1;
    // The batched model's answer alone (batch 1 on the same model and session).
    const absl::StatusOr<v1::InferenceResponse> alone =
        client().Orient(Request("gpu_batched", 10 + i));
    ASSERT_TRUE(alone.ok()) << alone.status();
    ASSERT_EQ(alone->timing().batch_size(), 1u);
    EXPECT_EQ(batched[i]->dynamic_probability().data(), alone->dynamic_probability().data())
        << "frame " << i << ": P(dynamic) of batch " << batched[i]->timing().batch_size()
        << " differs from batch 1";
    EXPECT_EQ(batched[i]->labels(), alone->labels()) << "frame " << i;
    EXPECT_EQ(batched[i]->orientation().data(), alone->orientation().data()) << "frame " << i;
  }
  EXPECT_TRUE(any_batched) << "4 concurrent frames within a 1 s delay were never batched";
}

// UINT8 and FLOAT16 planes go to the device as sent and are decoded there: the answer must be
// the one for the same values sent as FLOAT32, bit for bit.
TEST_F(GpuServingTest, CompactPlanesDecodedOnTheDeviceGiveTheFloat32Answer) {
  for (PlaneDtype dtype : {PlaneDtype::kUint8, PlaneDtype::kFloat16}) {
    SCOPED_TRACE(DtypeName(dtype));
    v1::InferenceRequest compact = Request("gpu_single", 21);
    *compact.mutable_grid() = wire::GridToProto(FixtureGrid(21), dtype);
    compact.set_decision_threshold(0.0f);  // every occupied cell dynamic: objects to compare
    // The floats the server decodes from those planes, sent as FLOAT32.
    v1::InferenceRequest floats = compact;
    *floats.mutable_grid() = wire::GridToProto(*wire::GridFromProto(compact.grid()));
    const absl::StatusOr<v1::InferenceResponse> a = client().Orient(compact);
    const absl::StatusOr<v1::InferenceResponse> b = client().Orient(floats);
    ASSERT_TRUE(a.ok()) << a.status();
    ASSERT_TRUE(b.ok()) << b.status();
    EXPECT_EQ(a->dynamic_probability().data(), b->dynamic_probability().data());
    EXPECT_EQ(a->labels(), b->labels());
    EXPECT_EQ(a->orientation().data(), b->orientation().data());
    // Objects read the velocities, which the server decodes on the host only for them.
    ASSERT_EQ(a->objects_size(), b->objects_size());
    ASSERT_GT(a->objects_size(), 0);
    for (int k = 0; k < a->objects_size(); ++k) {
      EXPECT_EQ(a->objects(k).SerializeAsString(), b->objects(k).SerializeAsString()) << k;
    }
  }
}

// UINT8 planes in shared memory are staged for the device straight from the client's region
// (not copied on the host first), and the answer goes back into it: the same answer as in band.
TEST_F(GpuServingTest, PlanesReadInPlaceFromSharedMemoryGiveTheInBandAnswer) {
  auto region = client::SharedMemoryRegion::Create(client(), "gpu", 1 << 20);
  ASSERT_TRUE(region.ok()) << region.status();
  v1::InferenceRequest in_band = Request("gpu_single", 31);
  *in_band.mutable_grid() = wire::GridToProto(FixtureGrid(31), PlaneDtype::kUint8);
  in_band.set_decision_threshold(0.0f);  // objects to compare
  v1::InferenceRequest shared = in_band;
  const absl::StatusOr<uint64_t> end = (*region)->MovePlanes(shared.mutable_grid(), 0);
  ASSERT_TRUE(end.ok()) << end.status();
  *shared.mutable_output_shared_memory() = (*region)->Ref(*end);
  const absl::StatusOr<v1::InferenceResponse> a = client().Orient(in_band);
  const absl::StatusOr<v1::InferenceResponse> b = client().Orient(shared);
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_TRUE(b.ok()) << b.status();
  const absl::StatusOr<std::span<const uint8_t>> labels = (*region)->Labels(*b);
  ASSERT_TRUE(labels.ok()) << labels.status();
  EXPECT_EQ(std::string(labels->begin(), labels->end()), a->labels());
  const std::size_t bytes = a->dynamic_probability().data().size();
  const absl::StatusOr<std::span<const std::byte>> p =
      (*region)->Bytes(b->dynamic_probability().shared_memory(), bytes);
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(p->data()), p->size()),
            a->dynamic_probability().data());
  ASSERT_EQ(a->objects_size(), b->objects_size());
  ASSERT_GT(a->objects_size(), 0);
  for (int k = 0; k < a->objects_size(); ++k) {
    EXPECT_EQ(a->objects(k).SerializeAsString(), b->objects(k).SerializeAsString()) << k;
  }
}

TEST_F(GpuServingTest, ModelInfoAndMetricsReportTheGpu) {
  const absl::StatusOr<v1::ModelInfo> info = client().GetModelInfo("gpu_single", "");
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->backend(), "cuda");
  EXPECT_FALSE(info->precision().empty());
  const std::string metrics = shared_->server->metrics().SerializeText();
  EXPECT_TRUE(
      absl::StrContains(metrics, "dog_model_memory_bytes{device=\"cuda:0\",model=\"gpu_single\""))
      << metrics;
}

}  // namespace
}  // namespace dog::server::testing
