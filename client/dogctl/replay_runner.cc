#include "client/dogctl/replay_runner.h"

#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>
#include <utility>

#include "absl/strings/str_cat.h"
#include "client/dogctl/pacer.h"

namespace dog::dogctl {
namespace {

using Clock = std::chrono::steady_clock;

double MillisSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace

absl::StatusOr<v1::InferenceRequest> MakeRequest(const std::string& grid_payload,
                                                 const ReplaySettings& settings) {
  v1::InferenceRequest request;
  if (!request.mutable_grid()->ParseFromString(grid_payload)) {
    return absl::DataLossError("grid record does not parse as dog.v1.DogGrid");
  }
  request.set_model_name(settings.model_name);
  return request;
}

absl::Status ReplayUnary(const client::DogClient& client, FrameSource& source,
                         const ReplaySettings& settings, ResultSink& sink, ReplayReport& report,
                         ProgressReporter& progress) {
  Pacer pacer(settings.realtime);
  while (true) {
    auto raw = source.Next();
    if (!raw.ok()) return raw.status();
    if (!raw->has_value()) return absl::OkStatus();
    RawFrame& frame = **raw;
    auto request = MakeRequest(frame.grid_payload, settings);
    if (!request.ok()) {
      return absl::DataLossError(
          absl::StrCat("frame ", frame.frame_index, ": ", request.status().message()));
    }
    pacer.Wait(request->grid().timestamp_us());
    const auto start = Clock::now();
    auto response = client.Run(settings.task, *request);
    const double latency = MillisSince(start);
    report.Add(response.status(), latency);
    if (absl::Status s = sink.Write(frame, response.ok() ? &*response : nullptr); !s.ok()) {
      return s;
    }
    progress.Update(report.frames_done);
  }
}

namespace {

// State shared by the stream's writer thread and its reader (the calling thread).
struct StreamShared {
  struct Pending {
    uint64_t sequence;
    RawFrame frame;
    Clock::time_point sent;
  };
  std::mutex mu;
  std::condition_variable cv;
  std::deque<Pending> pending;  // sent, not yet answered, in send order
  bool stop = false;            // reader gave up: writer must stop
  absl::Status writer_status;   // input error that ended the writer
};

void WriteFrames(client::StreamSession& session, FrameSource& source,
                 const ReplaySettings& settings, StreamShared& shared) {
  Pacer pacer(settings.realtime);
  absl::Status status;
  while (true) {
    auto raw = source.Next();
    if (!raw.ok()) {
      status = raw.status();
      break;
    }
    if (!raw->has_value()) break;
    RawFrame& frame = **raw;
    v1::StreamRequest request;
    request.set_sequence(frame.frame_index);
    request.set_task(settings.task);
    auto inference = MakeRequest(frame.grid_payload, settings);
    if (!inference.ok()) {
      status = absl::DataLossError(
          absl::StrCat("frame ", frame.frame_index, ": ", inference.status().message()));
      break;
    }
    pacer.Wait(inference->grid().timestamp_us());
    *request.mutable_request() = *std::move(inference);
    {
      std::unique_lock lock(shared.mu);
      shared.cv.wait(lock, [&] {
        return shared.stop ||
               shared.pending.size() < static_cast<std::size_t>(settings.max_in_flight);
      });
      if (shared.stop) break;
      shared.pending.push_back({frame.frame_index, std::move(frame), Clock::now()});
    }
    if (!session.Write(request)) break;  // the call ended; the reader sees why
  }
  session.WritesDone();
  std::lock_guard lock(shared.mu);
  shared.writer_status = status;
}

}  // namespace

absl::Status ReplayStream(const client::DogClient& client, FrameSource& source,
                          const ReplaySettings& settings, ResultSink& sink, ReplayReport& report,
                          ProgressReporter& progress) {
  auto session = client.OpenStream(settings.stream_deadline);
  if (!session.ok()) return session.status();
  StreamShared shared;
  std::thread writer([&] { WriteFrames(**session, source, settings, shared); });

  absl::Status loop_status;
  while (auto response = (*session)->Read()) {
    StreamShared::Pending pending;
    {
      std::lock_guard lock(shared.mu);
      if (shared.pending.empty()) {
        loop_status =
            absl::InternalError(absl::StrCat("stream: response for sequence ", response->sequence(),
                                             " arrived before its request was sent"));
        break;
      }
      pending = std::move(shared.pending.front());
      shared.pending.pop_front();
    }
    shared.cv.notify_all();
    if (response->sequence() != pending.sequence) {
      loop_status = absl::InternalError(absl::StrCat("stream: expected response for sequence ",
                                                     pending.sequence, ", got ",
                                                     response->sequence(), " (order broken)"));
      break;
    }
    const double latency =
        std::chrono::duration<double, std::milli>(Clock::now() - pending.sent).count();
    const absl::Status frame_status(static_cast<absl::StatusCode>(response->status().code()),
                                    response->status().message());
    report.Add(frame_status, latency);
    const bool ok = frame_status.ok();
    if (absl::Status s = sink.Write(pending.frame, ok ? &response->response() : nullptr); !s.ok()) {
      loop_status = s;
      break;
    }
    progress.Update(report.frames_done);
  }
  {
    std::lock_guard lock(shared.mu);
    shared.stop = true;
  }
  shared.cv.notify_all();
  if (!loop_status.ok()) (*session)->Cancel();
  writer.join();
  absl::Status call_status = (*session)->Finish();

  // Frames sent but never answered fail with the call's status.
  const absl::Status unanswered =
      !call_status.ok() ? call_status
                        : absl::UnavailableError("stream closed before the frame was answered");
  for (StreamShared::Pending& pending : shared.pending) {
    report.Add(unanswered, 0.0);
    if (absl::Status s = sink.Write(pending.frame, nullptr); !s.ok() && loop_status.ok()) {
      loop_status = s;
    }
  }
  if (!loop_status.ok()) return loop_status;
  if (!shared.writer_status.ok()) return shared.writer_status;
  if (!call_status.ok()) {
    return absl::Status(call_status.code(), absl::StrCat("stream: ", call_status.message()));
  }
  return absl::OkStatus();
}

}  // namespace dog::dogctl
