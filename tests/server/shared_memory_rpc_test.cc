// Shared memory through the RPCs (docs/shared-memory.md): registration and its refusals, planes
// read from a region and answers written into one, equal byte for byte to the same frame's
// in-band answer, and every bad reference refused with the field it names.
#include <sys/mman.h>
#include <unistd.h>

#include <cstring>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/shared_memory_region.h"
#include "core/baseline/nuss_baseline.h"
#include "core/io/shared_memory.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "server/inference_service.h"
#include "server/shared_memory_registry.h"
#include "tests/server/model_repo.h"
#include "tests/server/server_fixture.h"
#include "tests/util/grid_builder.h"
#include "wire/response_codec.h"

namespace dog::server::testing {
namespace {

using ::testing::HasSubstr;

constexpr uint64_t kRegionBytes = 4 << 20;

std::string BytesAt(const client::SharedMemoryRegion& region, const v1::SharedMemoryRef& ref,
                    uint64_t length) {
  absl::StatusOr<std::span<const std::byte>> bytes = region.Bytes(ref, length);
  EXPECT_TRUE(bytes.ok()) << bytes.status();
  if (!bytes.ok()) return "";
  return std::string(reinterpret_cast<const char*>(bytes->data()), bytes->size());
}

class SharedMemoryRpcTest : public ServerTest {
 protected:
  void SetUp() override {
    ServerConfig config = TestConfig();
    config.shared_memory = true;
    StartServer(config);
  }
  std::unique_ptr<client::SharedMemoryRegion> Region(const std::string& name,
                                                     uint64_t size = kRegionBytes) {
    auto region = client::SharedMemoryRegion::Create(client(), name, size);
    EXPECT_TRUE(region.ok()) << region.status();
    return region.ok() ? *std::move(region) : nullptr;
  }
};

TEST_F(SharedMemoryRpcTest, BaselineThroughSharedMemoryEqualsTheInBandAnswer) {
  const Grid grid = dog::testing::MakeDemoGrid(120, 160, 7);
  const v1::InferenceRequest in_band = RequestFor(grid, PlaneDtype::kUint8);
  const absl::StatusOr<v1::InferenceResponse> expected = client().Baseline(in_band);
  ASSERT_TRUE(expected.ok()) << expected.status();

  auto region = Region("baseline");
  ASSERT_NE(region, nullptr);
  v1::InferenceRequest shared = in_band;
  absl::StatusOr<uint64_t> end = region->MovePlanes(shared.mutable_grid(), 64);
  ASSERT_TRUE(end.ok()) << end.status();
  EXPECT_EQ(*end, 64 + 7 * 120 * 160);
  EXPECT_TRUE(shared.grid().vel_x().data().empty());
  EXPECT_LT(shared.ByteSizeLong(), 1000u);  // the gRPC message no longer carries the planes
  *shared.mutable_output_shared_memory() = region->Ref(*end);
  const absl::StatusOr<v1::InferenceResponse> got = client().Baseline(shared);
  ASSERT_TRUE(got.ok()) << got.status();

  EXPECT_TRUE(got->labels().empty());
  ASSERT_TRUE(got->has_labels_shared_memory());
  EXPECT_EQ(got->labels_shared_memory().region(), "baseline");
  EXPECT_EQ(got->labels_shared_memory().offset(), *end);
  absl::StatusOr<std::span<const uint8_t>> labels = region->Labels(*got);
  ASSERT_TRUE(labels.ok()) << labels.status();
  EXPECT_EQ(std::string(labels->begin(), labels->end()), expected->labels());
  ASSERT_EQ(got->objects_size(), expected->objects_size());
  for (int i = 0; i < got->objects_size(); ++i) {
    EXPECT_EQ(got->objects(i).SerializeAsString(), expected->objects(i).SerializeAsString());
  }
  // Planes in shared memory, answer in band: the same labels too.
  shared.clear_output_shared_memory();
  const absl::StatusOr<v1::InferenceResponse> mixed = client().Baseline(shared);
  ASSERT_TRUE(mixed.ok()) << mixed.status();
  EXPECT_EQ(mixed->labels(), expected->labels());
}

TEST_F(SharedMemoryRpcTest, BadReferencesAreRefusedNamingTheField) {
  const Grid grid = dog::testing::MakeDemoGrid(60, 80, 3);
  auto region = Region("refs", 1 << 16);
  ASSERT_NE(region, nullptr);
  v1::InferenceRequest request = RequestFor(grid, PlaneDtype::kUint8);
  ASSERT_TRUE(region->MovePlanes(request.mutable_grid(), 0).ok());

  v1::InferenceRequest unknown = request;
  unknown.mutable_grid()->mutable_vel_y()->mutable_shared_memory()->set_region("nope");
  absl::Status s = client().Baseline(unknown).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(s.message(), HasSubstr("grid.vel_y.shared_memory.region"));
  EXPECT_THAT(s.message(), HasSubstr("'nope'"));

  v1::InferenceRequest outside = request;
  outside.mutable_grid()->mutable_cov_vxy()->mutable_shared_memory()->set_offset((1 << 16) - 100);
  s = client().Baseline(outside).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("grid.cov_vxy.shared_memory.offset"));
  EXPECT_THAT(s.message(), HasSubstr("of 65536 bytes"));

  v1::InferenceRequest huge = request;
  huge.mutable_grid()->mutable_occ_mass()->mutable_shared_memory()->set_offset(~uint64_t{0});
  EXPECT_EQ(client().Baseline(huge).status().code(), absl::StatusCode::kInvalidArgument);

  // The answer (60 * 80 label bytes) would run past the region's end: refused before any work.
  v1::InferenceRequest no_room = request;
  *no_room.mutable_output_shared_memory() = region->Ref((1 << 16) - 60 * 80 + 1);
  s = client().Baseline(no_room).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("output_shared_memory.offset"));
  *no_room.mutable_output_shared_memory() = region->Ref((1 << 16) - 60 * 80);
  EXPECT_TRUE(client().Baseline(no_room).ok());  // exactly fits
}

TEST_F(SharedMemoryRpcTest, RegistrationRefusalsSayWhy) {
  auto region = Region("taken", 4096);
  ASSERT_NE(region, nullptr);
  absl::StatusOr<io::SharedMemoryFile> other = io::SharedMemoryFile::Create("other", 4096);
  ASSERT_TRUE(other.ok());
  absl::Status s = client().RegisterSharedMemory("taken", other->path(), 4096);
  EXPECT_EQ(s.code(), absl::StatusCode::kAlreadyExists);
  s = client().RegisterSharedMemory("bad name!", other->path(), 4096);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("name:"));
  s = client().RegisterSharedMemory("big", other->path(), 8192);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("byte_size: expected at most 4096"));

  const int fd = memfd_create("unsealed", MFD_CLOEXEC | MFD_ALLOW_SEALING);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(ftruncate(fd, 4096), 0);
  s = client().RegisterSharedMemory("unsealed", absl::StrCat("/proc/", getpid(), "/fd/", fd), 4096);
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(s.message(), HasSubstr("F_SEAL_SHRINK"));
  close(fd);

  EXPECT_EQ(client().UnregisterSharedMemory("never").code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(client().UnregisterSharedMemory("taken").ok());
  // The name is free again; a reference to the old region no longer resolves.
  v1::InferenceRequest request = RequestFor(dog::testing::MakeDemoGrid(8, 8, 1));
  *request.mutable_output_shared_memory() = region->Ref(0);
  EXPECT_EQ(client().Baseline(request).status().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(client().RegisterSharedMemory("taken", other->path(), 4096).ok());
  EXPECT_TRUE(client().UnregisterSharedMemory("taken").ok());
}

// A region is page-locked for the devices when it is registered (the pinner stands in for the
// cuda backend), and unpinned only once the last frame holding it lets go, before the mapping
// goes; a region that cannot be pinned still registers and serves.
TEST(SharedMemoryRegistryTest, RegionsArePinnedForTheirLifeAndServeUnpinned) {
  struct Pin : engine::HostMemoryPin {
    explicit Pin(int* alive) : alive(alive) { ++*alive; }
    ~Pin() override { --*alive; }
    int* alive;
  };
  int alive = 0;
  std::size_t pinned_bytes = 0;
  bool fail = false;
  SharedMemoryRegistry registry(
      SharedMemoryRegistry::Limits{},
      [&](std::span<std::byte> bytes) -> absl::StatusOr<std::unique_ptr<engine::HostMemoryPin>> {
        if (fail) return absl::UnavailableError("cannot pin");
        pinned_bytes = bytes.size();
        return std::make_unique<Pin>(&alive);
      });
  absl::StatusOr<io::SharedMemoryFile> file = io::SharedMemoryFile::Create("pinned", 8192);
  ASSERT_TRUE(file.ok()) << file.status();
  v1::RegisterSharedMemoryRequest request;
  request.set_name("a");
  request.set_path(file->path());
  request.set_byte_size(8192);
  ASSERT_TRUE(registry.Register(request).ok());
  EXPECT_EQ(alive, 1);
  EXPECT_EQ(pinned_bytes, 8192u);
  EXPECT_EQ(registry.pinned(), 1u);
  absl::StatusOr<std::shared_ptr<const SharedRegion>> held = registry.Find("a", "region");
  ASSERT_TRUE(held.ok());
  ASSERT_TRUE(registry.Unregister("a").ok());
  EXPECT_EQ(registry.pinned(), 0u);
  EXPECT_EQ(alive, 1);  // a frame still reads the region
  (*held)->bytes()[0] = std::byte{7};
  held->reset();
  EXPECT_EQ(alive, 0);

  fail = true;
  ASSERT_TRUE(registry.Register(request).ok());
  EXPECT_EQ(registry.pinned(), 0u);
  EXPECT_EQ(registry.size(), 1u);
  EXPECT_TRUE(registry.Find("a", "region").ok());
}

// Page-locked memory is capped: regions beyond the cap register unpinned, and the room comes
// back when a pinned one is unregistered.
TEST(SharedMemoryRegistryTest, PinningStopsAtTheCap) {
  struct Pin : engine::HostMemoryPin {};
  SharedMemoryRegistry registry(
      SharedMemoryRegistry::Limits{.max_pinned_bytes = 8192},
      [](std::span<std::byte>) -> absl::StatusOr<std::unique_ptr<engine::HostMemoryPin>> {
        return std::make_unique<Pin>();
      });
  absl::StatusOr<io::SharedMemoryFile> file = io::SharedMemoryFile::Create("capped", 8192);
  ASSERT_TRUE(file.ok()) << file.status();
  auto request = [&](const std::string& name, uint64_t bytes) {
    v1::RegisterSharedMemoryRequest r;
    r.set_name(name);
    r.set_path(file->path());
    r.set_byte_size(bytes);
    return r;
  };
  ASSERT_TRUE(registry.Register(request("a", 8192)).ok());
  EXPECT_EQ(registry.pinned(), 1u);
  ASSERT_TRUE(registry.Register(request("b", 4096)).ok());
  EXPECT_EQ(registry.pinned(), 1u);  // b is beyond the cap
  EXPECT_EQ(registry.size(), 2u);
  // A refused registration gives back what it reserved.
  EXPECT_EQ(registry.Register(request("a", 4096)).code(), absl::StatusCode::kAlreadyExists);
  EXPECT_EQ(registry.total_bytes(), 8192u + 4096u);
  ASSERT_TRUE(registry.Unregister("a").ok());
  ASSERT_TRUE(registry.Register(request("c", 8192)).ok());
  EXPECT_EQ(registry.pinned(), 1u);
  ASSERT_TRUE(registry.Unregister("b").ok());
  ASSERT_TRUE(registry.Register(request("d", 4096)).ok());
  EXPECT_EQ(registry.pinned(), 1u);  // c holds the whole cap
}

// Stream frames use shared memory like unary calls, each frame with its own answer slot; a bad
// reference fails its own frame in band and the stream goes on.
TEST_F(SharedMemoryRpcTest, StreamFramesReadAndAnswerThroughSharedMemory) {
  auto region = Region("stream");
  ASSERT_NE(region, nullptr);
  const Grid grid_a = dog::testing::MakeDemoGrid(50, 70, 4);
  const Grid grid_b = dog::testing::MakeDemoGrid(50, 70, 9);
  const absl::StatusOr<v1::InferenceResponse> expected_a =
      client().Baseline(RequestFor(grid_a, PlaneDtype::kUint8));
  const absl::StatusOr<v1::InferenceResponse> expected_b =
      client().Baseline(RequestFor(grid_b, PlaneDtype::kUint8));
  ASSERT_TRUE(expected_a.ok() && expected_b.ok());
  std::vector<v1::StreamRequest> frames(3);
  uint64_t at = 0;
  for (int i = 0; i < 3; ++i) {
    frames[i].set_sequence(100 + i);
    frames[i].set_task(v1::TASK_BASELINE);
    v1::InferenceRequest* r = frames[i].mutable_request();
    *r = RequestFor(i == 1 ? grid_b : grid_a, PlaneDtype::kUint8);
    absl::StatusOr<uint64_t> end = region->MovePlanes(r->mutable_grid(), at);
    ASSERT_TRUE(end.ok()) << end.status();
    *r->mutable_output_shared_memory() = region->Ref(*end);
    at = *end + 50 * 70;  // this frame's answer slot
  }
  frames[2].mutable_request()->mutable_grid()->mutable_vel_x()->mutable_shared_memory()->set_region(
      "gone");
  absl::StatusOr<std::unique_ptr<client::StreamSession>> session = client().OpenStream();
  ASSERT_TRUE(session.ok()) << session.status();
  for (const v1::StreamRequest& f : frames) ASSERT_TRUE((*session)->Write(f));
  (*session)->WritesDone();
  std::vector<v1::StreamResponse> responses;
  while (auto r = (*session)->Read()) responses.push_back(*std::move(r));
  EXPECT_TRUE((*session)->Finish().ok());
  ASSERT_EQ(responses.size(), 3u);
  for (int i = 0; i < 2; ++i) {
    ASSERT_EQ(responses[i].status().code(), 0) << responses[i].status().message();
    absl::StatusOr<std::span<const uint8_t>> labels = region->Labels(responses[i].response());
    ASSERT_TRUE(labels.ok()) << labels.status();
    EXPECT_EQ(std::string(labels->begin(), labels->end()),
              (i == 1 ? expected_b : expected_a)->labels());
  }
  EXPECT_EQ(responses[2].status().code(), static_cast<int>(grpc::StatusCode::NOT_FOUND));
  EXPECT_THAT(responses[2].status().message(), HasSubstr("grid.vel_x.shared_memory.region"));
}

class SharedMemoryOffTest : public ServerTest {
 protected:
  void SetUp() override { StartServer(); }  // shared-memory: false, the default
};

TEST_F(SharedMemoryOffTest, RegistrationAndReferencesAreRefused) {
  absl::StatusOr<io::SharedMemoryFile> file = io::SharedMemoryFile::Create("off", 4096);
  ASSERT_TRUE(file.ok());
  absl::Status s = client().RegisterSharedMemory("off", file->path(), 4096);
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(s.message(), HasSubstr("--shared-memory true"));
  v1::InferenceRequest request = RequestFor(dog::testing::MakeDemoGrid(8, 8, 1));
  request.mutable_grid()->mutable_occ_mass()->clear_data();
  request.mutable_grid()->mutable_occ_mass()->mutable_shared_memory()->set_region("off");
  s = client().Baseline(request).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(s.message(), HasSubstr("grid.occ_mass.shared_memory"));
}

TEST(SameHostPeerTest, OnlyUnixSocketsAndLoopbackAreLocal) {
  EXPECT_TRUE(IsSameHostPeer("unix:/tmp/dogserve.sock"));
  EXPECT_TRUE(IsSameHostPeer("ipv4:127.0.0.1:50123"));
  EXPECT_TRUE(IsSameHostPeer("ipv6:[::1]:50123"));
  EXPECT_TRUE(IsSameHostPeer("ipv6:%5B::1%5D:50123"));
  EXPECT_FALSE(IsSameHostPeer("ipv4:10.0.0.7:50123"));
  EXPECT_FALSE(IsSameHostPeer("ipv4:128.0.0.1:50123"));
  EXPECT_FALSE(IsSameHostPeer("ipv6:[::12]:50123"));
  EXPECT_FALSE(IsSameHostPeer("ipv6:[fe80::1]:50123"));
  EXPECT_FALSE(IsSameHostPeer(""));
}

// A CNN model with orientation heads: the probability and orientation planes written into the
// region equal the in-band planes, in every probability dtype.
TEST(SharedMemoryCnnTest, OrientPlanesInSharedMemoryEqualTheInBandPlanes) {
  ModelRepo repo;
  repo.Add("orient", "1", "alex_fcn4s_orient");
  ServerConfig config = CnnConfig(repo, {Spec("orient")});
  config.shared_memory = true;
  auto server = DogServer::Start(config, [](const std::string&) {});
  ASSERT_TRUE(server.ok()) << server.status();
  client::ClientOptions options;
  options.deadline = std::chrono::milliseconds(20000);
  absl::StatusOr<client::DogClient> client =
      client::DogClient::Connect((*server)->address(), options);
  ASSERT_TRUE(client.ok());
  auto region = client::SharedMemoryRegion::Create(*client, "cnn", kRegionBytes);
  ASSERT_TRUE(region.ok()) << region.status();
  const uint64_t cells = kFixtureRows * kFixtureCols;
  for (v1::PlaneDtype dtype :
       {v1::PLANE_DTYPE_UINT8, v1::PLANE_DTYPE_FLOAT16, v1::PLANE_DTYPE_FLOAT32}) {
    v1::InferenceRequest in_band = RequestFor(FixtureGrid(5), PlaneDtype::kUint8);
    in_band.set_model_name("orient");
    in_band.set_probability_dtype(dtype);
    in_band.set_include_orientation_plane(true);
    const absl::StatusOr<v1::InferenceResponse> expected = client->Orient(in_band);
    ASSERT_TRUE(expected.ok()) << expected.status();

    v1::InferenceRequest shared = in_band;
    absl::StatusOr<uint64_t> end = (*region)->MovePlanes(shared.mutable_grid(), 0);
    ASSERT_TRUE(end.ok());
    *shared.mutable_output_shared_memory() = (*region)->Ref(*end);
    const absl::StatusOr<v1::InferenceResponse> got = client->Orient(shared);
    ASSERT_TRUE(got.ok()) << got.status();

    EXPECT_EQ(BytesAt(**region, got->labels_shared_memory(), cells), expected->labels());
    const v1::Plane& p = got->dynamic_probability();
    EXPECT_EQ(p.dtype(), expected->dynamic_probability().dtype());
    EXPECT_EQ(p.scale(), expected->dynamic_probability().scale());
    EXPECT_TRUE(p.data().empty());
    EXPECT_EQ(p.shared_memory().offset(), *end + cells);  // right after the labels
    EXPECT_EQ(BytesAt(**region, p.shared_memory(), expected->dynamic_probability().data().size()),
              expected->dynamic_probability().data());
    const v1::Plane& o = got->orientation();
    EXPECT_EQ(o.shared_memory().offset(),
              p.shared_memory().offset() + expected->dynamic_probability().data().size());
    EXPECT_EQ(BytesAt(**region, o.shared_memory(), 4 * cells), expected->orientation().data());
    ASSERT_EQ(got->objects_size(), expected->objects_size());
    for (int i = 0; i < got->objects_size(); ++i) {
      EXPECT_EQ(got->objects(i).SerializeAsString(), expected->objects(i).SerializeAsString());
    }
  }
  region->reset();
  (*server)->Shutdown();
}

}  // namespace
}  // namespace dog::server::testing
