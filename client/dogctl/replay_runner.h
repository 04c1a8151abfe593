// The two replay loops of dogctl replay: one unary call per frame in order, or all frames over
// one Stream call with a bounded number in flight. Both pace frames (Pacer), record every frame's
// outcome in the report, write the --out recording and drive the progress display.
#ifndef DOG_CLIENT_DOGCTL_REPLAY_RUNNER_H_
#define DOG_CLIENT_DOGCTL_REPLAY_RUNNER_H_

#include <chrono>
#include <optional>
#include <string>

#include "absl/status/status.h"
#include "client/dog_client.h"
#include "client/dogctl/frame_source.h"
#include "client/dogctl/progress.h"
#include "client/dogctl/replay_report.h"
#include "client/dogctl/result_sink.h"
#include "dog/v1/inference.pb.h"

namespace dog::dogctl {

struct ReplaySettings {
  v1::Task task = v1::TASK_BASELINE;
  std::string model_name;  // empty: the server's default
  bool realtime = false;
  int max_in_flight = 8;  // stream mode: frames sent but not yet answered
  // Stream mode: deadline of the whole Stream call (nullopt: none).
  std::optional<std::chrono::system_clock::time_point> stream_deadline;
};

// The request for one frame: `grid_payload` is a serialized dog.v1.DogGrid.
absl::StatusOr<v1::InferenceRequest> MakeRequest(const std::string& grid_payload,
                                                 const ReplaySettings& settings);

// Per-frame errors go into `report` and do not stop the loop. The returned status is non-OK only
// for failures that end the replay: a corrupt input, a failing --out write, or a broken stream.
absl::Status ReplayUnary(const client::DogClient& client, FrameSource& source,
                         const ReplaySettings& settings, ResultSink& sink, ReplayReport& report,
                         ProgressReporter& progress);
absl::Status ReplayStream(const client::DogClient& client, FrameSource& source,
                          const ReplaySettings& settings, ResultSink& sink, ReplayReport& report,
                          ProgressReporter& progress);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_REPLAY_RUNNER_H_
