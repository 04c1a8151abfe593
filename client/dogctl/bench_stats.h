// The measurement side of dogctl bench (no gRPC): per-request samples, window summaries
// (throughput, nearest-rank latency percentiles from latency_stats.h, errors by code, client send
// and receive time, the server's stage breakdown), the stability rule, and Poisson arrivals.
#ifndef DOG_CLIENT_DOGCTL_BENCH_STATS_H_
#define DOG_CLIENT_DOGCTL_BENCH_STATS_H_

#include <cstdint>
#include <map>
#include <random>
#include <span>
#include <string>
#include <vector>

namespace dog::dogctl {

// Server-side stage times of one answer (dog.v1.StageTiming), microseconds.
struct ServerStages {
  double decode_us = 0, queue_us = 0, preprocess_us = 0, infer_us = 0, postprocess_us = 0,
         encode_us = 0, total_us = 0;
};

struct Sample {
  uint64_t index = 0;           // request number within the step (frame = index % frames)
  double latency_us = 0.0;      // request due (open loop) or sent (closed loop) -> answer parsed
  double send_us = -1.0;        // client serialisation of the request; < 0 when not measured
  double recv_us = -1.0;        // client parsing of the response; < 0 when not measured
  std::string code = "OK";      // status code name
  ServerStages server;          // OK answers only
  double response_bytes = 0.0;  // serialized InferenceResponse, OK answers only
};

struct WindowStats {
  double duration_s = 0.0;
  uint64_t requests = 0;  // answered (OK or not)
  uint64_t ok = 0;
  double throughput = 0.0;  // OK answers per second
  double p50_us = 0, p90_us = 0, p95_us = 0, p99_us = 0, max_us = 0, avg_us = 0;  // OK answers
  std::map<std::string, uint64_t> errors;  // code name -> count (not OK)
  double send_us = -1.0, recv_us = -1.0;   // means over OK answers; < 0 when not measured
  ServerStages server;                     // means over OK answers
  double response_bytes = 0.0;             // mean over OK answers
};

// Summary of `samples` collected over `duration_s` seconds.
WindowStats Summarize(std::span<const Sample> samples, double duration_s);

// Whether the last `windows` entries of `history` agree: each one's throughput and p99 latency
// lie within `percent` % of their mean over those windows (perf_analyzer's rule). False when
// there are fewer windows or any has no OK answer.
bool IsStable(std::span<const WindowStats> history, int windows, double percent);

// Exponentially distributed inter-arrival times (a Poisson process of `rate` per second),
// deterministic for a seed: u from the top 53 bits of std::mt19937_64 in (0, 1], gap = -ln(u) /
// rate. Not thread-safe.
class PoissonArrivals {
 public:
  PoissonArrivals(double rate_per_s, uint64_t seed) : rate_(rate_per_s), rng_(seed) {}
  double NextGapSeconds();

 private:
  double rate_;
  std::mt19937_64 rng_;
};

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_BENCH_STATS_H_
