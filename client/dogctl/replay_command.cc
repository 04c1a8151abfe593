// dogctl replay: sends every frame of a recording to a server and summarises the outcome.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>

#include "absl/strings/str_cat.h"
#include "client/dog_client.h"
#include "client/dogctl/client_flags.h"
#include "client/dogctl/commands.h"
#include "client/dogctl/flags.h"
#include "client/dogctl/frame_source.h"
#include "client/dogctl/progress.h"
#include "client/dogctl/replay_report.h"
#include "client/dogctl/replay_runner.h"
#include "client/dogctl/result_sink.h"

namespace dog::dogctl {
namespace {

v1::Task TaskFromName(const std::string& name) {
  if (name == "segment") return v1::TASK_SEGMENT;
  if (name == "orient") return v1::TASK_ORIENT;
  return v1::TASK_BASELINE;
}

int Fail(const absl::Status& status) {
  std::fprintf(stderr, "dogctl replay: %s\n", status.ToString().c_str());
  return 1;
}

}  // namespace

int RunReplayCommand(std::span<const std::string> args) {
  std::string input, task, rate = "max", out, model;
  bool stream = false;
  int64_t max_in_flight = 8;
  ClientFlags client_flags;
  FlagParser parser("dogctl replay",
                    "Sends every frame of a recording to dogserve (one unary call per frame, or "
                    "over one Stream call with --stream) and prints a summary: frames, errors by "
                    "status code, fps and client latency percentiles. Exits 1 when any frame "
                    "failed.");
  parser.AddPositional("FILE.dogrec", "Recording to replay", &input);
  parser.AddChoice("task", {"baseline", "segment", "orient"}, "What to compute per frame", &task);
  parser.Require("task");
  parser.AddChoice("rate", {"realtime", "max"},
                   "realtime: pace frames by their timestamp_us; max: as fast as answers come",
                   &rate);
  parser.AddString("out", "FILE.dogrec",
                   "Write the frames with their results (kResult records) to this recording", &out);
  parser.AddBool("stream", "Send all frames over one bidirectional Stream call", &stream);
  parser.AddInt("max-in-flight", "N", "--stream: frames sent but not yet answered", &max_in_flight,
                1, 4096);
  parser.AddString("model", "NAME", "Model to run (default: the server's default for the task)",
                   &model);
  AddClientFlags(parser, &client_flags);
  if (absl::Status s = parser.Parse(args); !s.ok()) return ReportUsageError(parser, s);
  if (parser.help_requested()) {
    std::fputs(parser.Usage().c_str(), stdout);
    return 0;
  }

  auto scan = ScanRecording(input);
  if (!scan.ok()) return Fail(scan.status());
  auto source = FrameSource::Open(input);
  if (!source.ok()) return Fail(source.status());
  auto client = client::DogClient::Connect(client_flags.server, ToClientOptions(client_flags));
  if (!client.ok()) return Fail(client.status());

  ReplaySettings settings;
  settings.task = TaskFromName(task);
  settings.model_name = model;
  settings.realtime = rate == "realtime";
  settings.max_in_flight = static_cast<int>(max_in_flight);
  if (stream) {
    // The whole call may take one deadline per frame, plus the recording's own duration when
    // paced in real time.
    auto budget = std::chrono::milliseconds(client_flags.deadline_ms) * (scan->frames + 1);
    if (settings.realtime) {
      budget += std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::microseconds(
          std::max<int64_t>(0, scan->last_timestamp_us - scan->first_timestamp_us)));
    }
    settings.stream_deadline = std::chrono::system_clock::now() + budget;
  }

  v1::RecordingHeader header;
  header.set_format_version(1);
  header.set_producer("dogctl replay");
  header.set_created_us(std::chrono::duration_cast<std::chrono::microseconds>(
                            std::chrono::system_clock::now().time_since_epoch())
                            .count());
  if (source->header().has_value()) {
    header.set_scenario(source->header()->scenario());
    header.set_seed(source->header()->seed());
    *header.mutable_parameters() = source->header()->parameters();
  }
  (*header.mutable_parameters())["replay.source"] = input;
  (*header.mutable_parameters())["replay.server"] = client_flags.server;
  (*header.mutable_parameters())["replay.task"] = task;
  (*header.mutable_parameters())["replay.mode"] = stream ? "stream" : "unary";
  auto sink = ResultSink::Create(out, header);
  if (!sink.ok()) return Fail(sink.status());

  ReplayReport report;
  report.frames_total = scan->frames;
  ProgressReporter progress(stderr, IsTerminal(stderr), "replay", scan->frames);
  const auto start = std::chrono::steady_clock::now();
  absl::Status status = stream ? ReplayStream(*client, *source, settings, *sink, report, progress)
                               : ReplayUnary(*client, *source, settings, *sink, report, progress);
  report.elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  progress.Finish(report.frames_done);
  // A replay that ended early keeps no --out file (the writer removes its partial file).
  if (status.ok()) status = sink->Close();

  std::fputs(FormatReplaySummary(report).c_str(), stdout);
  if (!out.empty() && status.ok()) std::printf("results:  %s\n", out.c_str());
  std::fflush(stdout);
  if (!status.ok()) return Fail(status);
  return report.error_count() == 0 && report.frames_done == report.frames_total ? 0 : 1;
}

}  // namespace dog::dogctl
