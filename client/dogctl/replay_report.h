// Outcome of a replay: frame counts, errors by status code, throughput and client latency.
#ifndef DOG_CLIENT_DOGCTL_REPLAY_REPORT_H_
#define DOG_CLIENT_DOGCTL_REPLAY_REPORT_H_

#include <cstdint>
#include <map>
#include <string>

#include "absl/status/status.h"
#include "client/dogctl/latency_stats.h"

namespace dog::dogctl {

struct ReplayReport {
  uint64_t frames_total = 0;  // frames in the recording
  uint64_t frames_done = 0;   // frames answered (OK or error)
  uint64_t frames_ok = 0;
  std::map<std::string, uint64_t> errors;  // status code name -> count
  std::string first_error;                 // message of the first failed frame
  double elapsed_s = 0.0;
  LatencyStats latency_ms;  // client-side, request sent -> response received, OK frames

  // Records one frame's outcome; latency is only kept for OK frames.
  void Add(const absl::Status& status, double latency_ms);
  uint64_t error_count() const { return frames_done - frames_ok; }
};

// The closing summary, several lines:
//   frames:   100 of 100 (100 ok, 0 errors)
//   errors:   DEADLINE_EXCEEDED 3, UNAVAILABLE 1          (only when there are errors)
//   first error: ...
//   rate:     45.2 fps over 2.21 s
//   latency:  p50 4.10 ms  p90 6.02 ms  p99 9.88 ms  max 12.01 ms  (client, OK frames)
std::string FormatReplaySummary(ReplayReport& report);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_REPLAY_REPORT_H_
