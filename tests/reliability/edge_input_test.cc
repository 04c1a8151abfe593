// Bad input at the edges of the wire contract, swept systematically through a real in-process
// server (docs/reliability.md, "Bad input"): every channel x dtype with wrong byte counts, NaN and
// Inf in every channel and float dtype, non-finite UINT8 maps, geometry at and past its limits,
// unknown enum values, messages exactly at and one byte over the size limit, unknown models and
// versions. Each case must be answered with the expected code and a message naming the field,
// must be counted, and the server must answer a good request right after it.
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "google/protobuf/unknown_field_set.h"
#include "gtest/gtest.h"
#include "tests/reliability/reliability_util.h"
#include "tests/server/model_repo.h"
#include "tests/server/server_fixture.h"
#include "tests/util/grid_builder.h"

namespace dog::server::testing {
namespace {

using ::testing::HasSubstr;

constexpr int kRows = 16;
constexpr int kCols = 24;

struct Dtype {
  v1::PlaneDtype wire;
  PlaneDtype core;
  const char* name;
  std::size_t size;
};
constexpr Dtype kDtypes[] = {
    {v1::PLANE_DTYPE_FLOAT32, PlaneDtype::kFloat32, "FLOAT32", 4},
    {v1::PLANE_DTYPE_FLOAT16, PlaneDtype::kFloat16, "FLOAT16", 2},
    {v1::PLANE_DTYPE_UINT8, PlaneDtype::kUint8, "UINT8", 1},
};

class EdgeInputTest : public ServerTest {
 protected:
  void SetUp() override { StartServer(); }

  // A valid request: a demo scene, every plane FLOAT32.
  v1::InferenceRequest Good() const {
    return RequestFor(dog::testing::MakeDemoGrid(kRows, kCols, 3));
  }
  // Sends `bad` as Baseline, checks code and message, then checks that a good request is still
  // answered. Returns the number of rejections (1) for the metric check.
  void ExpectRejected(const v1::InferenceRequest& bad, absl::StatusCode code,
                      const std::string& message_part) {
    const absl::StatusOr<v1::InferenceResponse> r = client().Baseline(bad);
    EXPECT_EQ(r.status().code(), code) << r.status();
    EXPECT_THAT(std::string(r.status().message()), HasSubstr(message_part));
    ASSERT_TRUE(client().Baseline(good_).ok());
    ++rejected_;
  }
  std::string Metrics() { return server().metrics().SerializeText(); }

  const v1::InferenceRequest good_ = Good();
  int rejected_ = 0;
};

TEST_F(EdgeInputTest, WrongByteCountInEveryChannelAndDtypeIsRejectedBeforeDecoding) {
  for (int c = 0; c < kNumChannels; ++c) {
    const std::string channel(ChannelName(static_cast<Channel>(c)));
    for (const Dtype& dtype : kDtypes) {
      const std::size_t expected = static_cast<std::size_t>(kRows) * kCols * dtype.size;
      // Empty, one byte short, one byte long, twice the size, and FLOAT32's byte count (a
      // client that sets the dtype but sends float32 data).
      const std::size_t float32_bytes = static_cast<std::size_t>(kRows) * kCols * 4;
      for (const std::size_t size :
           {std::size_t{0}, expected - 1, expected + 1, 2 * expected, float32_bytes}) {
        if (size == expected) continue;
        SCOPED_TRACE(absl::StrCat(channel, " ", dtype.name, " ", size, " bytes"));
        v1::InferenceRequest bad = good_;
        v1::Plane* plane = MutablePlane(bad.mutable_grid(), channel);
        plane->set_dtype(dtype.wire);
        plane->set_scale(1.0f / 255);
        plane->set_offset(0.0f);
        plane->set_data(std::string(size, '\0'));
        ExpectRejected(bad, absl::StatusCode::kInvalidArgument,
                       absl::StrCat("grid.", channel, ".data: expected ", expected, " bytes (",
                                    kRows, " x ", kCols, " ", dtype.name, "), got ", size));
      }
    }
  }
  EXPECT_EQ(rejected_, kNumChannels * (4 + 5 + 5));
  EXPECT_THAT(Metrics(), HasSubstr(absl::StrCat(
                             "dog_rejected_requests_total{reason=\"invalid_grid\"} ", rejected_)));
}

TEST_F(EdgeInputTest, NanAndInfInEveryChannelAndFloatDtypeAreRejectedNamingTheCell) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const Grid grid = dog::testing::MakeDemoGrid(kRows, kCols, 3);
  constexpr int kRow = 3, kCol = 5;
  for (int c = 0; c < kNumChannels; ++c) {
    const auto channel = static_cast<Channel>(c);
    const std::string name(ChannelName(channel));
    for (const float value : {nan, inf, -inf}) {
      for (const PlaneDtype dtype : {PlaneDtype::kFloat32, PlaneDtype::kFloat16}) {
        SCOPED_TRACE(absl::StrCat(name, " ", value, " ", std::string(DtypeName(dtype))));
        Grid damaged = grid;
        damaged.plane(channel)[kRow * kCols + kCol] = value;
        v1::InferenceRequest bad = RequestFor(damaged, dtype);
        const std::string shown = std::isnan(value) ? "nan" : value > 0 ? "inf" : "-inf";
        ExpectRejected(bad, absl::StatusCode::kInvalidArgument,
                       absl::StrCat("grid.", name, ": cell (row ", kRow, ", col ", kCol, ") is ",
                                    shown, "; expected a finite value"));
      }
    }
  }
  EXPECT_EQ(rejected_, kNumChannels * 3 * 2);
}

TEST_F(EdgeInputTest, NonFiniteOrNonPositiveUint8MapsAreRejectedInEveryChannel) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  struct MapCase {
    float scale, offset;
    const char* field;
  };
  const MapCase cases[] = {{nan, 0.0f, "scale"},   {inf, 0.0f, "scale"},   {-inf, 0.0f, "scale"},
                           {0.0f, 0.0f, "scale"},  {-0.5f, 0.0f, "scale"}, {0.01f, nan, "offset"},
                           {0.01f, inf, "offset"}, {0.01f, -inf, "offset"}};
  for (int c = 0; c < kNumChannels; ++c) {
    const std::string channel(ChannelName(static_cast<Channel>(c)));
    for (const MapCase& m : cases) {
      SCOPED_TRACE(absl::StrCat(channel, " scale ", m.scale, " offset ", m.offset));
      v1::InferenceRequest bad = good_;
      v1::Plane* plane = MutablePlane(bad.mutable_grid(), channel);
      plane->set_dtype(v1::PLANE_DTYPE_UINT8);
      plane->set_scale(m.scale);
      plane->set_offset(m.offset);
      plane->set_data(std::string(kRows * kCols, '\0'));
      ExpectRejected(bad, absl::StatusCode::kInvalidArgument,
                     absl::StrCat("grid.", channel, ".", m.field, ": expected a finite value"));
    }
  }
  EXPECT_EQ(rejected_, kNumChannels * 8);
}

TEST_F(EdgeInputTest, GeometryAtAndPastItsLimitsIsRejectedNamingTheField) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  using Mutate = std::function<void(v1::DogGrid*)>;
  struct Case {
    const char* name;
    Mutate mutate;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"rows 4097", [](auto* g) { g->set_rows(4097); }, "grid.rows: expected 1..4096, got 4097"},
      {"cols 4097", [](auto* g) { g->set_cols(4097); }, "grid.cols: expected 1..4096, got 4097"},
      // A client that writes -1 into the uint32 fields sends 4294967295.
      {"rows -1", [](auto* g) { g->set_rows(static_cast<uint32_t>(-1)); },
       "grid.rows: expected 1..4096, got 4294967295"},
      {"cols -1", [](auto* g) { g->set_cols(static_cast<uint32_t>(-1)); },
       "grid.cols: expected 1..4096, got 4294967295"},
      {"rows 0 cols 0",
       [](auto* g) {
         g->set_rows(0);
         g->set_cols(0);
       },
       "grid.rows: expected 1..4096, got 0"},
      {"cell size negative", [](auto* g) { g->set_cell_size_m(-0.15f); },
       "grid.cell_size_m: expected a finite value > 0, got -0.15"},
      {"cell size -0", [](auto* g) { g->set_cell_size_m(-0.0f); }, "grid.cell_size_m"},
      {"cell size inf", [inf](auto* g) { g->set_cell_size_m(inf); }, "grid.cell_size_m"},
      {"cell size -inf", [inf](auto* g) { g->set_cell_size_m(-inf); }, "grid.cell_size_m"},
      {"origin x nan", [nan](auto* g) { g->mutable_origin()->set_x_m(nan); },
       "grid.origin: expected finite coordinates"},
      {"origin y inf", [inf](auto* g) { g->mutable_origin()->set_y_m(inf); }, "grid.origin"},
      // Declared sizes far larger than the data: refused on the byte count (before the 4096 x
      // 4096 x 7 planes, 470 MB, are allocated; reliability_alloc_test measures that).
      {"4096 x 4096 declared, 16 x 24 sent",
       [](auto* g) {
         g->set_rows(4096);
         g->set_cols(4096);
       },
       absl::StrCat("grid.occ_mass.data: expected 67108864 bytes (4096 x 4096 FLOAT32), got ",
                    kRows * kCols * 4)},
      {"4096 x 1 declared",
       [](auto* g) {
         g->set_rows(4096);
         g->set_cols(1);
       },
       "grid.occ_mass.data: expected 16384 bytes (4096 x 1 FLOAT32)"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    v1::InferenceRequest bad = good_;
    c.mutate(bad.mutable_grid());
    ExpectRejected(bad, absl::StatusCode::kInvalidArgument, c.message);
  }
  // The largest grid the server accepts (4096 cells in one dimension) is served.
  const absl::StatusOr<v1::InferenceResponse> tall =
      client().Baseline(RequestFor(dog::testing::MakeDemoGrid(4096, 8, 1)));
  ASSERT_TRUE(tall.ok()) << tall.status();
  EXPECT_EQ(tall->labels().size(), 4096u * 8);
}

TEST_F(EdgeInputTest, UnknownEnumValuesAreRejectedNamingTheField) {
  for (const int value : {4, 255, -1, std::numeric_limits<int32_t>::max()}) {
    SCOPED_TRACE(value);
    v1::InferenceRequest bad = good_;
    bad.mutable_grid()->mutable_cov_vxy()->set_dtype(static_cast<v1::PlaneDtype>(value));
    ExpectRejected(bad, absl::StatusCode::kInvalidArgument,
                   absl::StrCat("grid.cov_vxy.dtype: expected FLOAT32 (1), FLOAT16 (2) or UINT8 "
                                "(3), got ",
                                value, " (unknown)"));
    // The response dtype a client asks for is checked too (it used to fall back to UINT8).
    v1::InferenceRequest bad_response = good_;
    bad_response.set_probability_dtype(static_cast<v1::PlaneDtype>(value));
    ExpectRejected(bad_response, absl::StatusCode::kInvalidArgument,
                   absl::StrCat("probability_dtype: expected UNSPECIFIED (0), FLOAT32 (1), "
                                "FLOAT16 (2) or UINT8 (3), got ",
                                value));
  }
  EXPECT_THAT(Metrics(), HasSubstr("dog_rejected_requests_total{reason=\"invalid_parameters\"} 4"));
  // Stream tasks: unknown values are answered in band and the stream goes on.
  absl::StatusOr<std::unique_ptr<client::StreamSession>> session = client().OpenStream();
  ASSERT_TRUE(session.ok());
  const std::vector<int> tasks = {4, 99, -1, 3};
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    v1::StreamRequest frame;
    frame.set_sequence(i);
    frame.set_task(static_cast<v1::Task>(tasks[i]));
    *frame.mutable_request() = good_;
    ASSERT_TRUE((*session)->Write(frame));
  }
  (*session)->WritesDone();
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const std::optional<v1::StreamResponse> r = (*session)->Read();
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->sequence(), i);
    if (tasks[i] == 3) {
      EXPECT_EQ(r->status().code(), 0) << r->status().message();
    } else {
      EXPECT_EQ(r->status().code(), static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
      EXPECT_EQ(r->status().message(),
                absl::StrCat("task: expected TASK_SEGMENT, TASK_ORIENT or TASK_BASELINE, got ",
                             tasks[i]));
    }
  }
  EXPECT_FALSE((*session)->Read().has_value());
  EXPECT_TRUE((*session)->Finish().ok());
}

TEST_F(EdgeInputTest, UnknownFieldsFromANewerClientAreIgnored) {
  v1::InferenceRequest newer = good_;
  newer.GetReflection()->MutableUnknownFields(&newer)->AddVarint(99, 1);
  newer.mutable_grid()
      ->GetReflection()
      ->MutableUnknownFields(newer.mutable_grid())
      ->AddLengthDelimited(77, "future plane");
  const absl::StatusOr<v1::InferenceResponse> r = client().Baseline(newer);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(r->labels(), client().Baseline(good_)->labels());
}

TEST_F(EdgeInputTest, MessagesAtTheSizeLimitAreServedAndOneByteMoreIsRefused) {
  TearDown();
  ServerConfig config = TestConfig();
  config.max_receive_mib = 1;
  StartServer(config);
  constexpr std::size_t kLimit = 1u << 20;
  // Unary: the request is padded through grid.source_id (not echoed in the response).
  const v1::InferenceRequest at = PaddedTo(good_, kLimit);
  ASSERT_EQ(at.ByteSizeLong(), kLimit);
  const absl::StatusOr<v1::InferenceResponse> served = client().Baseline(at);
  EXPECT_TRUE(served.ok()) << served.status();
  const v1::InferenceRequest over = PaddedTo(good_, kLimit + 1);
  ASSERT_EQ(over.ByteSizeLong(), kLimit + 1);
  const absl::StatusOr<v1::InferenceResponse> refused = client().Baseline(over);
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kResourceExhausted) << refused.status();
  EXPECT_THAT(std::string(refused.status().message()),
              HasSubstr(absl::StrCat("(", kLimit + 1, " vs. ", kLimit, ")")));
  EXPECT_TRUE(client().Baseline(good_).ok());

  // Stream: a frame at the limit is answered; one byte more ends the call (gRPC refuses the
  // message, not just the frame) with RESOURCE_EXHAUSTED, after the earlier answers.
  v1::StreamRequest frame;
  frame.set_sequence(1);
  frame.set_task(v1::TASK_BASELINE);
  // The frame's size: the request's plus the frame's own fields and the request's length prefix.
  auto frame_of_size = [&](std::size_t bytes) {
    std::size_t request_bytes = bytes - 8;
    for (int step = 0; step < 4; ++step) {
      *frame.mutable_request() = PaddedTo(good_, request_bytes);
      request_bytes += bytes - frame.ByteSizeLong();
    }
  };
  absl::StatusOr<std::unique_ptr<client::StreamSession>> session = client().OpenStream();
  ASSERT_TRUE(session.ok());
  frame_of_size(kLimit);
  ASSERT_EQ(frame.ByteSizeLong(), kLimit);
  ASSERT_TRUE((*session)->Write(frame));
  std::optional<v1::StreamResponse> first = (*session)->Read();
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->status().code(), 0) << first->status().message();
  frame.set_sequence(2);
  frame_of_size(kLimit + 1);
  ASSERT_EQ(frame.ByteSizeLong(), kLimit + 1);
  (*session)->Write(frame);  // may already see the closed call
  (*session)->WritesDone();
  EXPECT_FALSE((*session)->Read().has_value());
  EXPECT_EQ((*session)->Finish().code(), absl::StatusCode::kResourceExhausted);
  session->reset();
  EXPECT_TRUE(WaitForMetric(server(), "dog_stream_active 0"));
  EXPECT_TRUE(client().Baseline(good_).ok());
}

// Unknown models and versions, against a server with one CNN model "m" (version 1, with
// orientation heads).
class UnknownModelTest : public ServerTest {
 protected:
  void SetUp() override {
    repo_.Add("m", "1", "vgg_fcn32s_orient");
    StartServer(CnnConfig(repo_, {Spec("m")}));
  }
  ModelRepo repo_;
};

TEST_F(UnknownModelTest, UnknownModelsAndVersionsAreNotFoundOnEveryRpc) {
  const v1::InferenceRequest good = RequestFor(FixtureGrid(1));
  struct Case {
    v1::Task task;
    std::string model, version, message;
  };
  const std::vector<Case> cases = {
      {v1::TASK_SEGMENT, "no_such_model", "",
       "model \"no_such_model\" is not loaded; loaded models: \"m\", \"nuss_baseline\""},
      {v1::TASK_SEGMENT, "m", "9",
       "model \"m\" version \"9\" is not loaded; loaded versions: \"1\""},
      {v1::TASK_ORIENT, "no_such_model", "7", "model \"no_such_model\" is not loaded"},
      {v1::TASK_ORIENT, "m", "01", "model \"m\" version \"01\" is not loaded"},
      {v1::TASK_SEGMENT, "", "9", "model \"m\" version \"9\" is not loaded"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(absl::StrCat(c.task, " ", c.model, " ", c.version));
    v1::InferenceRequest bad = good;
    bad.set_model_name(c.model);
    bad.set_model_version(c.version);
    const absl::StatusOr<v1::InferenceResponse> r = client().Run(c.task, bad);
    EXPECT_EQ(r.status().code(), absl::StatusCode::kNotFound) << r.status();
    EXPECT_THAT(std::string(r.status().message()), HasSubstr(c.message));
    ASSERT_TRUE(client().Segment(good).ok());
  }
  for (const auto& [name, version] : std::vector<std::pair<std::string, std::string>>{
           {"m", "9"}, {"nuss_baseline", "2"}, {"no_such_model", ""}}) {
    const absl::StatusOr<v1::ModelInfo> info = client().GetModelInfo(name, version);
    EXPECT_EQ(info.status().code(), absl::StatusCode::kNotFound) << info.status();
    EXPECT_THAT(std::string(info.status().message()), HasSubstr(absl::StrCat("\"", name, "\"")));
  }
  // Baseline ignores model_name by contract (inference.proto): served by nuss_baseline.
  v1::InferenceRequest baseline = good;
  baseline.set_model_name("no_such_model");
  EXPECT_EQ(client().Baseline(baseline).value().model_name(), "nuss_baseline");
  // In a stream the answer is in band and the stream goes on.
  absl::StatusOr<std::unique_ptr<client::StreamSession>> session = client().OpenStream();
  ASSERT_TRUE(session.ok());
  for (uint64_t sequence : {5, 6}) {
    v1::StreamRequest frame;
    frame.set_sequence(sequence);
    frame.set_task(v1::TASK_SEGMENT);
    *frame.mutable_request() = good;
    if (sequence == 5) frame.mutable_request()->set_model_version("9");
    ASSERT_TRUE((*session)->Write(frame));
  }
  (*session)->WritesDone();
  const std::optional<v1::StreamResponse> unknown = (*session)->Read();
  ASSERT_TRUE(unknown.has_value());
  EXPECT_EQ(unknown->status().code(), static_cast<int>(grpc::StatusCode::NOT_FOUND));
  EXPECT_THAT(unknown->status().message(), HasSubstr("version \"9\" is not loaded"));
  const std::optional<v1::StreamResponse> served = (*session)->Read();
  ASSERT_TRUE(served.has_value());
  EXPECT_EQ(served->status().code(), 0) << served->status().message();
  EXPECT_FALSE((*session)->Read().has_value());
  EXPECT_TRUE((*session)->Finish().ok());
  const std::string metrics = server().metrics().SerializeText();
  EXPECT_THAT(metrics, HasSubstr("dog_rejected_requests_total{reason=\"unknown_model\"} 9"));
  // Names a client asks for never become label values.
  EXPECT_THAT(metrics, ::testing::Not(HasSubstr("no_such_model")));
}

}  // namespace
}  // namespace dog::server::testing
