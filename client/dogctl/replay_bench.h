// dogctl bench --replay-timing: every frame of a recording sent once at its own timestamp (frame
// k at start + t_k - t_0), as a sensor would deliver it, and the frames whose answer arrived more
// than the deadline after they were due (or failed) counted as misses.
#ifndef DOG_CLIENT_DOGCTL_REPLAY_BENCH_H_
#define DOG_CLIENT_DOGCTL_REPLAY_BENCH_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/dog_client.h"
#include "client/dogctl/bench_load.h"
#include "client/dogctl/bench_stats.h"
#include "nlohmann/json.hpp"

namespace dog::dogctl {

struct ReplayBenchResult {
  double deadline_ms = 0;
  double duration_s = 0;  // recording span
  WindowStats stats;
  uint64_t frames = 0;
  uint64_t missed = 0;                  // late or failed
  std::vector<uint64_t> missed_frames;  // indices into the recording, ascending
};

// The schedule: offsets t_k - t_0, with timestamps going backwards clamped to the previous one.
std::vector<std::chrono::microseconds> ReplaySchedule(const std::vector<int64_t>& timestamps_us);

// Misses of `samples` (index = frame) against `deadline_ms`.
ReplayBenchResult ScoreReplay(std::vector<Sample> samples, double deadline_ms, double duration_s);

absl::StatusOr<ReplayBenchResult> RunReplayBench(const client::DogClient& client,
                                                 const std::vector<v1::InferenceRequest>& requests,
                                                 const std::vector<int64_t>& timestamps_us,
                                                 const LoadSettings& load, double deadline_ms,
                                                 int max_outstanding);

std::string FormatReplayBench(const ReplayBenchResult& result);
nlohmann::json ReplayBenchJson(const ReplayBenchResult& result);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_REPLAY_BENCH_H_
