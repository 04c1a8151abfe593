// The reports of dogctl bench: a table on stdout, CSV whose column names follow Triton's
// perf_analyzer where they mean the same thing (times in microseconds), JSON
// (schemas/bench_report.schema.json) and a PNG plot of latency percentiles against throughput.
//
// CSV columns: Concurrency | Request Rate, Inferences/Second, Client Send,
// Network+Server Send/Recv, Server Queue, Server Compute Input, Server Compute Infer,
// Server Compute Output, Client Recv, p50 latency, p90 latency, p95 latency, p99 latency,
// Avg latency, then dogctl's own: Max latency, Server Total, Requests, Errors, Stable.
// Mapping: Server Compute Input = decode + preprocess, Server Compute Output = postprocess +
// encode (dog.v1.StageTiming); Network+Server Send/Recv = Avg latency - Client Send - Client Recv
// - Server Total (at least 0). Client Send/Recv are empty in stream mode (not measured).
#ifndef DOG_CLIENT_DOGCTL_BENCH_OUTPUT_H_
#define DOG_CLIENT_DOGCTL_BENCH_OUTPUT_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/dogctl/bench_stats.h"
#include "nlohmann/json.hpp"

namespace dog::dogctl {

struct StepResult {
  bool open_loop = false;  // level is a request rate (1/s) instead of a concurrency
  double level = 0.0;
  bool stable = false;
  int windows = 0;    // measurement windows run
  WindowStats stats;  // over the last stability windows (or all, when unstable)
};

std::string BenchTable(const std::vector<StepResult>& steps);
std::string BenchCsv(const std::vector<StepResult>& steps);
nlohmann::json StepJson(const StepResult& step);
// PNG bytes: p50, p90, p99 latency (ms) against throughput (1/s), one marker per step.
absl::StatusOr<std::string> BenchPlotPng(const std::vector<StepResult>& steps,
                                         const std::string& title);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_BENCH_OUTPUT_H_
