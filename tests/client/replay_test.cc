// dogctl replay's pieces: the frame reader, the results writer, the summary, and both replay
// loops against the in-process echo server (frame 13 fails there with INVALID_ARGUMENT).
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "absl/strings/str_cat.h"
#include "client/dog_client.h"
#include "client/dogctl/frame_source.h"
#include "client/dogctl/progress.h"
#include "client/dogctl/replay_report.h"
#include "client/dogctl/replay_runner.h"
#include "client/dogctl/result_sink.h"
#include "core/io/record_log.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/client/echo_server.h"

namespace dog::dogctl {
namespace {

using ::testing::HasSubstr;

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          (name + "_" + std::to_string(::getpid()) + ".dogrec"))
      .string();
}

// A recording of `frames` grids (frame k has frame_index k, timestamp k * 10 ms) with a ground
// truth record after every even frame.
std::string WriteInput(const std::string& name, int frames) {
  const std::string path = TempPath(name);
  auto writer = io::RecordWriter::Create(path);
  EXPECT_TRUE(writer.ok());
  v1::RecordingHeader header;
  header.set_producer("test");
  header.set_seed(9);
  EXPECT_TRUE(writer->Append(io::RecordType::kHeader, header.SerializeAsString()).ok());
  for (int k = 0; k < frames; ++k) {
    v1::DogGrid grid;
    grid.set_frame_index(k);
    grid.set_timestamp_us(k * 10000);
    grid.set_rows(1);
    grid.set_cols(1);
    EXPECT_TRUE(writer->Append(io::RecordType::kGrid, grid.SerializeAsString()).ok());
    if (k % 2 == 0) {
      v1::GroundTruth truth;
      truth.set_frame_index(k);
      EXPECT_TRUE(writer->Append(io::RecordType::kGroundTruth, truth.SerializeAsString()).ok());
    }
  }
  EXPECT_TRUE(writer->Close().ok());
  return path;
}

TEST(FrameSourceTest, ReadsFramesWithAttachments) {
  const std::string path = WriteInput("frame_source", 5);
  auto scan = ScanRecording(path);
  ASSERT_TRUE(scan.ok()) << scan.status();
  EXPECT_EQ(scan->frames, 5u);
  EXPECT_EQ(scan->first_timestamp_us, 0);
  EXPECT_EQ(scan->last_timestamp_us, 40000);
  EXPECT_EQ(*CountFrames(path), 5u);

  auto source = FrameSource::Open(path);
  ASSERT_TRUE(source.ok());
  ASSERT_TRUE(source->header().has_value());
  EXPECT_EQ(source->header()->seed(), 9u);
  for (uint64_t k = 0; k < 5; ++k) {
    auto frame = source->Next();
    ASSERT_TRUE(frame.ok() && frame->has_value());
    EXPECT_EQ((*frame)->frame_index, k);
    EXPECT_EQ((*frame)->attached.size(), k % 2 == 0 ? 1u : 0u);
  }
  auto end = source->Next();
  ASSERT_TRUE(end.ok());
  EXPECT_FALSE(end->has_value());

  auto third = ReadFrame(path, 2);
  ASSERT_TRUE(third.ok());
  EXPECT_EQ(third->grid.frame_index(), 2u);
  EXPECT_TRUE(third->truth.has_value());
  EXPECT_FALSE(third->result.has_value());
  auto beyond = ReadFrame(path, 5);
  EXPECT_EQ(beyond.status().code(), absl::StatusCode::kOutOfRange);
  EXPECT_THAT(std::string(beyond.status().message()), HasSubstr("has 5 frames"));
  EXPECT_EQ(FrameSource::Open(path + ".missing").status().code(), absl::StatusCode::kNotFound);
  std::filesystem::remove(path);
}

// Damage in the record after frame 3's grid: frames 0..3 are still returned (frame 3 without
// what the damaged record held), then the damage is reported, and it stays reported.
TEST(FrameSourceTest, FramesBeforeDamageAreReturnedThenTheDamage) {
  const std::string path = WriteInput("frame_source_damaged", 6);
  std::string bytes;
  {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    ASSERT_NE(f, nullptr);
    char buffer[4096];
    for (std::size_t n; (n = std::fread(buffer, 1, sizeof(buffer), f)) > 0;)
      bytes.append(buffer, n);
    std::fclose(f);
  }
  // Records: 0 header; 1 grid 0, 2 truth 0, 3 grid 1, 4 grid 2, 5 truth 2, 6 grid 3, 7 grid 4:
  // record 7 is the one after frame 3's grid.
  std::size_t pos = 8;
  for (int record = 0; record < 7; ++record) {
    uint32_t length = 0;
    std::memcpy(&length, bytes.data() + pos, 4);
    pos += 9 + length;
  }
  bytes[pos + 9] = static_cast<char>(bytes[pos + 9] ^ 0x01);  // first payload byte of record 7
  const std::string damaged = TempPath("frame_source_flipped");
  {
    std::FILE* f = std::fopen(damaged.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    std::fwrite(bytes.data(), 1, bytes.size(), f);
    std::fclose(f);
  }
  auto source = FrameSource::Open(damaged);
  ASSERT_TRUE(source.ok());
  for (uint64_t k = 0; k < 4; ++k) {
    auto frame = source->Next();
    ASSERT_TRUE(frame.ok()) << "frame " << k << ": " << frame.status();
    ASSERT_TRUE(frame->has_value());
    EXPECT_EQ((*frame)->frame_index, k);
  }
  for (int again = 0; again < 2; ++again) {
    auto next = source->Next();
    EXPECT_EQ(next.status().code(), absl::StatusCode::kDataLoss);
    EXPECT_THAT(std::string(next.status().message()),
                HasSubstr(absl::StrCat("record 7 (frame 4) at byte ", pos, ": checksum mismatch")));
  }
  EXPECT_TRUE(ReadFrame(damaged, 3).ok());
  EXPECT_EQ(ReadFrame(damaged, 4).status().code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(ScanRecording(damaged).status().code(), absl::StatusCode::kDataLoss);
  std::filesystem::remove(path);
  std::filesystem::remove(damaged);
}

TEST(ReplayReportTest, SummaryListsErrorsAndPercentiles) {
  ReplayReport report;
  report.frames_total = 5;
  for (int i = 1; i <= 3; ++i) report.Add(absl::OkStatus(), i * 2.0);
  report.Add(absl::DeadlineExceededError("late"), 0);
  report.Add(absl::DeadlineExceededError("late again"), 0);
  report.elapsed_s = 2.0;
  const std::string summary = FormatReplaySummary(report);
  EXPECT_THAT(summary, HasSubstr("frames:   5 of 5 (3 ok, 2 errors)"));
  EXPECT_THAT(summary, HasSubstr("errors:   DEADLINE_EXCEEDED 2"));
  EXPECT_THAT(summary, HasSubstr("first error: DEADLINE_EXCEEDED: late"));
  EXPECT_THAT(summary, HasSubstr("rate:     2.5 fps over 2.00 s"));
  EXPECT_THAT(summary, HasSubstr("p50 4.00 ms  p90 6.00 ms  p99 6.00 ms  max 6.00 ms"));
}

class ReplayLoopTest : public ::testing::TestWithParam<bool> {};

TEST_P(ReplayLoopTest, AllFramesAnsweredInOrderWithResults) {
  const bool stream = GetParam();
  testing::TestServer server;
  auto client = client::DogClient::Connect(server.address());
  ASSERT_TRUE(client.ok());
  const std::string input = WriteInput(stream ? "replay_in_s" : "replay_in_u", 20);
  const std::string output = TempPath(stream ? "replay_out_s" : "replay_out_u");
  auto source = FrameSource::Open(input);
  ASSERT_TRUE(source.ok());
  v1::RecordingHeader header;
  header.set_producer("dogctl replay");
  auto sink = ResultSink::Create(output, header);
  ASSERT_TRUE(sink.ok());
  ReplaySettings settings;
  settings.task = v1::TASK_ORIENT;
  settings.max_in_flight = 3;
  ReplayReport report;
  report.frames_total = 20;
  std::FILE* devnull = std::fopen("/dev/null", "w");
  ASSERT_NE(devnull, nullptr);
  ProgressReporter progress(devnull, false, "replay", 20);
  absl::Status status = stream ? ReplayStream(*client, *source, settings, *sink, report, progress)
                               : ReplayUnary(*client, *source, settings, *sink, report, progress);
  std::fclose(devnull);
  ASSERT_TRUE(status.ok()) << status;
  ASSERT_TRUE(sink->Close().ok());
  EXPECT_EQ(report.frames_done, 20u);
  EXPECT_EQ(report.frames_ok, 19u);
  EXPECT_EQ(report.errors["INVALID_ARGUMENT"], 1u);
  EXPECT_EQ(report.latency_ms.count(), 19u);

  // Output: header, then every frame in order; all but frame 13 carry a result of the right task;
  // ground truth is kept.
  auto out = FrameSource::Open(output);
  ASSERT_TRUE(out.ok()) << out.status();
  ASSERT_TRUE(out->header().has_value());
  EXPECT_EQ(out->header()->producer(), "dogctl replay");
  for (uint64_t k = 0; k < 20; ++k) {
    auto raw = out->Next();
    ASSERT_TRUE(raw.ok() && raw->has_value()) << k;
    auto frame = ParseFrame(**raw);
    ASSERT_TRUE(frame.ok());
    EXPECT_EQ(frame->grid.frame_index(), k);
    EXPECT_EQ(frame->truth.has_value(), k % 2 == 0) << k;
    ASSERT_EQ(frame->result.has_value(), k != 13) << k;
    if (frame->result.has_value()) {
      EXPECT_EQ(frame->result->frame_index(), k);
      EXPECT_EQ(frame->result->task(), v1::TASK_ORIENT);
    }
  }
  EXPECT_FALSE(out->Next()->has_value());
  std::filesystem::remove(input);
  std::filesystem::remove(output);
}

TEST_P(ReplayLoopTest, UnreachableServerFailsEveryFrame) {
  const bool stream = GetParam();
  auto client = client::DogClient::Connect(
      "127.0.0.1:1", client::ClientOptions{.deadline = std::chrono::milliseconds(500)});
  ASSERT_TRUE(client.ok());
  const std::string input = WriteInput(stream ? "replay_down_s" : "replay_down_u", 3);
  auto source = FrameSource::Open(input);
  ASSERT_TRUE(source.ok());
  auto sink = ResultSink::Create("", v1::RecordingHeader());
  ASSERT_TRUE(sink.ok());
  ReplaySettings settings;
  settings.stream_deadline = std::chrono::system_clock::now() + std::chrono::seconds(2);
  ReplayReport report;
  std::FILE* devnull = std::fopen("/dev/null", "w");
  ProgressReporter progress(devnull, false, "replay", 3);
  absl::Status status = stream ? ReplayStream(*client, *source, settings, *sink, report, progress)
                               : ReplayUnary(*client, *source, settings, *sink, report, progress);
  std::fclose(devnull);
  EXPECT_EQ(report.frames_ok, 0u);
  if (stream) {
    EXPECT_FALSE(status.ok()) << "a stream that never opened is a replay failure";
  } else {
    EXPECT_TRUE(status.ok());
    EXPECT_EQ(report.errors["UNAVAILABLE"], 3u);
  }
  std::filesystem::remove(input);
}

INSTANTIATE_TEST_SUITE_P(UnaryAndStream, ReplayLoopTest, ::testing::Bool(),
                         [](const auto& info) { return info.param ? "Stream" : "Unary"; });

}  // namespace
}  // namespace dog::dogctl
