// A grid header that declares far more cells than the message carries must be refused before
// anything of the declared size is allocated (error-policy.md: "sizes are checked before
// anything is allocated"). tests/util/largest_allocation.h records the largest request of this
// test binary; the codec is called directly and through a real in-process server.
#include <string>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/server/server_fixture.h"
#include "tests/util/grid_builder.h"
#include "tests/util/largest_allocation.h"
#include "wire/grid_codec.h"

namespace dog::server::testing {
namespace {

using ::testing::HasSubstr;

// 4096 x 4096 declared (the largest accepted geometry: 7 planes of 64 MiB), 16 x 16 sent.
v1::InferenceRequest Inflated(v1::PlaneDtype dtype) {
  v1::InferenceRequest request = RequestFor(dog::testing::MakeDemoGrid(16, 16, 1),
                                            static_cast<PlaneDtype>(static_cast<int>(dtype)));
  request.mutable_grid()->set_rows(4096);
  request.mutable_grid()->set_cols(4096);
  return request;
}

constexpr std::size_t kBound = 1u << 20;  // far below one declared plane (16 to 64 MiB)

TEST(DeclaredSizeAllocTest, CodecRefusesInflatedHeadersWithoutLargeAllocations) {
  for (v1::PlaneDtype dtype :
       {v1::PLANE_DTYPE_FLOAT32, v1::PLANE_DTYPE_FLOAT16, v1::PLANE_DTYPE_UINT8}) {
    SCOPED_TRACE(dtype);
    const v1::InferenceRequest request = Inflated(dtype);
    dog::testing::ResetLargestAllocation();
    const absl::StatusOr<Grid> grid = wire::GridFromProto(request.grid());
    const std::size_t largest = dog::testing::LargestAllocation();
    EXPECT_EQ(grid.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(grid.status().message()), HasSubstr("grid.occ_mass.data: expected"));
    EXPECT_LT(largest, 4096u) << "an allocation followed the declared size";
    RecordProperty(absl::StrCat("codec_largest_bytes_dtype_", dtype), static_cast<int>(largest));
  }
}

TEST(DeclaredSizeAllocTest, ServerRefusesInflatedHeadersWithoutLargeAllocations) {
  absl::StatusOr<std::unique_ptr<DogServer>> server = DogServer::Start(TestConfig());
  ASSERT_TRUE(server.ok()) << server.status();
  absl::StatusOr<client::DogClient> client = client::DogClient::Connect((*server)->address());
  ASSERT_TRUE(client.ok());
  ASSERT_TRUE(client->Baseline(RequestFor(dog::testing::MakeDemoGrid(16, 16, 1))).ok());
  for (v1::PlaneDtype dtype :
       {v1::PLANE_DTYPE_FLOAT32, v1::PLANE_DTYPE_FLOAT16, v1::PLANE_DTYPE_UINT8}) {
    SCOPED_TRACE(dtype);
    const v1::InferenceRequest request = Inflated(dtype);
    dog::testing::ResetLargestAllocation();
    const absl::StatusOr<v1::InferenceResponse> r = client->Baseline(request);
    const std::size_t largest = dog::testing::LargestAllocation();
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << r.status();
    EXPECT_LT(largest, kBound) << "the server allocated " << largest << " bytes for a refused "
                               << "request";
    RecordProperty(absl::StrCat("server_largest_bytes_dtype_", dtype), static_cast<int>(largest));
    // Also in a stream (the same path, through the stream reactor).
    absl::StatusOr<std::unique_ptr<client::StreamSession>> session = client->OpenStream();
    ASSERT_TRUE(session.ok());
    v1::StreamRequest frame;
    frame.set_task(v1::TASK_BASELINE);
    *frame.mutable_request() = request;
    dog::testing::ResetLargestAllocation();
    ASSERT_TRUE((*session)->Write(frame));
    (*session)->WritesDone();
    const std::optional<v1::StreamResponse> answer = (*session)->Read();
    EXPECT_LT(dog::testing::LargestAllocation(), kBound);
    ASSERT_TRUE(answer.has_value());
    EXPECT_EQ(answer->status().code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
    EXPECT_FALSE((*session)->Read().has_value());
    EXPECT_TRUE((*session)->Finish().ok());
  }
  (*server)->Shutdown();
}

}  // namespace
}  // namespace dog::server::testing
