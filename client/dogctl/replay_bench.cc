#include "client/dogctl/replay_bench.h"

#include <algorithm>
#include <atomic>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"

namespace dog::dogctl {

std::vector<std::chrono::microseconds> ReplaySchedule(const std::vector<int64_t>& timestamps_us) {
  std::vector<std::chrono::microseconds> schedule;
  int64_t previous = 0;
  for (std::size_t k = 0; k < timestamps_us.size(); ++k) {
    const int64_t offset = std::max(previous, timestamps_us[k] - timestamps_us.front());
    schedule.emplace_back(offset);
    previous = offset;
  }
  return schedule;
}

ReplayBenchResult ScoreReplay(std::vector<Sample> samples, double deadline_ms, double duration_s) {
  ReplayBenchResult r;
  r.deadline_ms = deadline_ms;
  r.duration_s = duration_s;
  r.frames = samples.size();
  r.stats = Summarize(samples, duration_s);
  for (const Sample& s : samples) {
    if (s.code != "OK" || s.latency_us > deadline_ms * 1000.0) r.missed_frames.push_back(s.index);
  }
  std::sort(r.missed_frames.begin(), r.missed_frames.end());
  r.missed = r.missed_frames.size();
  return r;
}

absl::StatusOr<ReplayBenchResult> RunReplayBench(const client::DogClient& client,
                                                 const std::vector<v1::InferenceRequest>& requests,
                                                 const std::vector<int64_t>& timestamps_us,
                                                 const LoadSettings& load, double deadline_ms,
                                                 int max_outstanding) {
  StepSpec spec;
  spec.mode = StepSpec::Mode::kSchedule;
  spec.schedule = ReplaySchedule(timestamps_us);
  spec.max_outstanding = max_outstanding;
  SampleSink sink;
  std::atomic<bool> stop{false};
  const auto start = std::chrono::steady_clock::now();
  if (absl::Status s =
          RunStep(std::span<const client::DogClient>(&client, 1), requests, load, spec, stop, sink);
      !s.ok()) {
    return s;
  }
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return ScoreReplay(sink.Take(), deadline_ms, elapsed);
}

std::string FormatReplayBench(const ReplayBenchResult& r) {
  std::string out = absl::StrFormat(
      "replay at original timing: %d frames in %.2f s, %d missed the %.1f ms deadline (%.2f %%)\n"
      "latency:  p50 %.2f ms  p90 %.2f ms  p99 %.2f ms  max %.2f ms  (OK frames)\n",
      r.frames, r.duration_s, r.missed, r.deadline_ms,
      r.frames ? 100.0 * static_cast<double>(r.missed) / static_cast<double>(r.frames) : 0.0,
      r.stats.p50_us / 1e3, r.stats.p90_us / 1e3, r.stats.p99_us / 1e3, r.stats.max_us / 1e3);
  if (!r.missed_frames.empty()) {
    std::vector<uint64_t> first(r.missed_frames.begin(),
                                r.missed_frames.begin() + std::min<std::size_t>(20, r.missed));
    absl::StrAppend(&out, "missed frames: ", absl::StrJoin(first, ", "),
                    r.missed > first.size() ? ", ..." : "", "\n");
  }
  for (const auto& [code, n] : r.stats.errors)
    absl::StrAppend(&out, "errors: ", code, " ", n, "\n");
  return out;
}

nlohmann::json ReplayBenchJson(const ReplayBenchResult& r) {
  return {{"deadline_ms", r.deadline_ms},
          {"duration_s", r.duration_s},
          {"frames", r.frames},
          {"missed", r.missed},
          {"missed_frames", r.missed_frames},
          {"errors", r.stats.errors},
          {"latency_us",
           {{"p50", r.stats.p50_us},
            {"p90", r.stats.p90_us},
            {"p95", r.stats.p95_us},
            {"p99", r.stats.p99_us},
            {"max", r.stats.max_us},
            {"avg", r.stats.avg_us}}}};
}

}  // namespace dog::dogctl
