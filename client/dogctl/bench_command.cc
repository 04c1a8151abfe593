// dogctl bench: load and latency testing of dogserve (closed-loop concurrency sweep, open-loop
// Poisson request rates, replay at the recording's own timing with deadline misses).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "client/dog_client.h"
#include "client/dogctl/bench_frames.h"
#include "client/dogctl/bench_load.h"
#include "client/dogctl/bench_output.h"
#include "client/dogctl/bench_shared_memory.h"
#include "client/dogctl/client_flags.h"
#include "client/dogctl/commands.h"
#include "client/dogctl/flags.h"
#include "client/dogctl/output_files.h"
#include "client/dogctl/replay_bench.h"
#include "core/grid/grid.h"

namespace dog::dogctl {
namespace {

int Fail(const absl::Status& status) {
  std::fprintf(stderr, "dogctl bench: %s\n", status.ToString().c_str());
  return 1;
}

// "1,2,4" or "START:END:STEP" (linear, inclusive).
absl::StatusOr<std::vector<double>> ParseLevels(const std::string& text, const char* flag,
                                                double min_value) {
  std::vector<double> levels;
  const std::vector<std::string> range = absl::StrSplit(text, ':');
  auto number = [&](absl::string_view s, double* v) {
    return absl::SimpleAtod(s, v) && *v >= min_value && *v <= 1e7;
  };
  const auto bad = absl::InvalidArgumentError(absl::StrCat(
      "--", flag, ": expected a list like 1,2,4 or START:END:STEP of numbers >= ", min_value,
      ", got '", text, "'"));
  if (range.size() == 3) {
    double a = 0, b = 0, step = 0;
    if (!number(range[0], &a) || !number(range[1], &b) || !number(range[2], &step) || step <= 0 ||
        b < a || (b - a) / step > 1000) {
      return bad;
    }
    for (double v = a; v <= b + 1e-9; v += step) levels.push_back(v);
    return levels;
  }
  for (absl::string_view part : absl::StrSplit(text, ',', absl::SkipEmpty())) {
    double v = 0;
    if (!number(part, &v)) return bad;
    levels.push_back(v);
  }
  if (levels.empty()) return bad;
  return levels;
}

struct SweepSettings {
  double warmup_s = 1.0;
  double window_s = 2.0;
  double stability_percent = 10.0;
  int stability_windows = 3;
  int max_windows = 10;
  int max_outstanding = 4096;
};

absl::StatusOr<StepResult> RunMeasuredStep(std::span<const client::DogClient> clients,
                                           const std::vector<v1::InferenceRequest>& requests,
                                           const LoadSettings& load, const StepSpec& spec,
                                           const SweepSettings& sweep, const std::string& name) {
  SampleSink sink;
  std::atomic<bool> stop{false};
  absl::Status load_status;
  std::thread runner([&] { load_status = RunStep(clients, requests, load, spec, stop, sink); });
  std::this_thread::sleep_for(std::chrono::duration<double>(sweep.warmup_s));
  sink.Take();  // warm-up answers are not measured
  std::vector<std::vector<Sample>> windows;
  std::vector<WindowStats> history;
  StepResult result;
  result.open_loop = spec.mode == StepSpec::Mode::kOpen;
  result.level = result.open_loop ? spec.rate : spec.concurrency;
  auto last = std::chrono::steady_clock::now();
  while (static_cast<int>(history.size()) < sweep.max_windows) {
    std::this_thread::sleep_for(std::chrono::duration<double>(sweep.window_s));
    const auto now = std::chrono::steady_clock::now();
    windows.push_back(sink.Take());
    history.push_back(Summarize(windows.back(), std::chrono::duration<double>(now - last).count()));
    last = now;
    const WindowStats& w = history.back();
    std::fprintf(stderr, "bench %s: window %zu: %.1f/s p50 %.2f ms p99 %.2f ms, %llu errors\n",
                 name.c_str(), history.size(), w.throughput, w.p50_us / 1e3, w.p99_us / 1e3,
                 static_cast<unsigned long long>(w.requests - w.ok));
    if (IsStable(history, sweep.stability_windows, sweep.stability_percent)) {
      result.stable = true;
      break;
    }
  }
  stop = true;
  runner.join();
  if (!load_status.ok()) return load_status;
  const std::size_t used =
      result.stable ? static_cast<std::size_t>(sweep.stability_windows) : windows.size();
  std::vector<Sample> merged;
  double duration = 0;
  for (std::size_t i = windows.size() - used; i < windows.size(); ++i) {
    merged.insert(merged.end(), windows[i].begin(), windows[i].end());
    duration += history[i].duration_s;
  }
  result.windows = static_cast<int>(history.size());
  result.stats = Summarize(merged, duration);
  return result;
}

}  // namespace

int RunBenchCommand(std::span<const std::string> args) {
  std::string input, task = "baseline", model, concurrency = "1", rates, csv, json_out, plot,
                     generate = "600x600", plane_dtype = "float32", probability_dtype = "uint8";
  int64_t frames = 0, generated = 20, stability_windows = 3, max_windows = 10,
          max_outstanding = 4096, seed = 1, connections = 1;
  double warmup = 1.0, window_ms = 2000, stability = 10.0, miss_ms = 100.0;
  bool stream = false, replay = false, omit_probability = false, serialize_per_call = false,
       shared_memory = false;
  ClientFlags client_flags;
  FlagParser parser(
      "dogctl bench",
      "Load and latency test of dogserve. Closed loop: a sweep over --concurrency (requests "
      "outstanding); open loop: --request-rate (Poisson arrivals, latency from the scheduled "
      "time). Each step warms up, then measures windows until the last --stability-windows "
      "agree within --stability-percent on throughput and p99 (or --max-windows). Reports a "
      "table, --csv (perf_analyzer column names), --json and a --plot of latency percentiles "
      "against throughput. --replay-timing sends each frame of the recording at its own "
      "timestamp once and reports the frames answered later than --miss-deadline-ms.");
  parser.AddPositional("FILE.dogrec", "Recording whose grids are sent (default: generated frames)",
                       &input, /*required=*/false);
  parser.AddChoice("task", {"baseline", "segment", "orient"}, "What to compute per request", &task);
  parser.AddString("model", "NAME", "Model (default: the server's default for the task)", &model);
  parser.AddBool("stream", "Send over one bidirectional Stream call instead of unary calls",
                 &stream);
  parser.AddBool("serialize-per-call",
                 "Serialise every unary call's request anew (counted in its latency) instead of "
                 "once per step",
                 &serialize_per_call);
  parser.AddBool("shared-memory",
                 "Send the planes and take the answers' labels and planes through a shared-memory "
                 "region registered with the server instead of through gRPC (client on the "
                 "server's host, server started with --shared-memory true; closed loop, unary "
                 "calls or --stream)",
                 &shared_memory);
  parser.AddInt("connections", "N",
                "Unary calls rotate over N connections of their own (one HTTP/2 connection "
                "carries every call otherwise; it can limit high-throughput runs)",
                &connections, 1, 64);
  parser.AddString("concurrency", "LIST", "Closed-loop steps: 1,2,4 or START:END:STEP",
                   &concurrency);
  parser.AddString("request-rate", "LIST", "Open-loop steps in requests/s (Poisson)", &rates);
  parser.AddDouble("warmup-s", "S", "Warm-up per step (not measured)", &warmup, 0.0, 3600.0);
  parser.AddDouble("window-ms", "MS", "Measurement window", &window_ms, 50.0, 3600e3);
  parser.AddDouble("stability-percent", "P", "Windows agree within P %", &stability, 0.1, 100.0);
  parser.AddInt("stability-windows", "N", "Consecutive windows that must agree", &stability_windows,
                1, 100);
  parser.AddInt("max-windows", "N", "Windows per step at most", &max_windows, 1, 10000);
  parser.AddInt("max-outstanding", "N", "Open loop: requests outstanding at most", &max_outstanding,
                1, 1 << 20);
  parser.AddInt("seed", "S", "Seed of the Poisson arrivals and generated frames", &seed, 0,
                INT64_MAX);
  parser.AddInt("frames", "N", "Use at most N frames of the recording (0: all)", &frames, 0,
                1 << 30);
  parser.AddString("generate", "ROWSxCOLS", "Size of generated frames (no recording)", &generate);
  parser.AddInt("generate-frames", "N", "Number of generated frames", &generated, 1, 10000);
  parser.AddChoice("plane-dtype", {"float32", "float16", "uint8"},
                   "Encoding of the grid planes sent (a recording's planes are re-encoded)",
                   &plane_dtype);
  parser.AddChoice("probability-dtype", {"uint8", "float16", "float32"},
                   "Encoding of the dynamic-probability plane asked for", &probability_dtype);
  parser.AddBool("omit-probability", "Ask the server not to return the probability plane",
                 &omit_probability);
  parser.AddBool("replay-timing", "Replay the recording once at its original frame timing",
                 &replay);
  parser.AddDouble("miss-deadline-ms", "MS", "--replay-timing: a frame later than this missed",
                   &miss_ms, 0.1, 3600e3);
  parser.AddString("csv", "FILE", "Write the steps as CSV", &csv);
  parser.AddString("json", "FILE", "Write the report as JSON", &json_out);
  parser.AddString("plot", "FILE.png", "Plot latency percentiles against throughput", &plot);
  AddClientFlags(parser, &client_flags);
  if (absl::Status s = parser.Parse(args); !s.ok()) return ReportUsageError(parser, s);
  if (parser.help_requested()) {
    std::fputs(parser.Usage().c_str(), stdout);
    return 0;
  }
  if (parser.IsSet("concurrency") && !rates.empty()) {
    return ReportUsageError(
        parser, absl::InvalidArgumentError("--concurrency and --request-rate exclude each other"));
  }
  if (replay && input.empty()) {
    return ReportUsageError(parser,
                            absl::InvalidArgumentError("--replay-timing: needs FILE.dogrec"));
  }
  if (shared_memory && (replay || !rates.empty())) {
    return ReportUsageError(
        parser, absl::InvalidArgumentError("--shared-memory: closed-loop calls only (not with "
                                           "--replay-timing or --request-rate)"));
  }
  auto levels = rates.empty() ? ParseLevels(concurrency, "concurrency", 1)
                              : ParseLevels(rates, "request-rate", 0.001);
  if (!levels.ok()) return ReportUsageError(parser, levels.status());
  int rows = 0, cols = 0;
  if (input.empty()) {
    const std::vector<std::string> dims = absl::StrSplit(generate, 'x');
    if (dims.size() != 2 || !absl::SimpleAtoi(dims[0], &rows) ||
        !absl::SimpleAtoi(dims[1], &cols) || rows < 8 || cols < 8 || rows > kMaxGridDim ||
        cols > kMaxGridDim) {
      return ReportUsageError(
          parser, absl::InvalidArgumentError(absl::StrCat("--generate: expected ROWSxCOLS with 8..",
                                                          kMaxGridDim, ", got '", generate, "'")));
    }
  }

  absl::StatusOr<BenchFrames> loaded =
      input.empty() ? GenerateBenchFrames(rows, cols, static_cast<int>(generated),
                                          static_cast<uint64_t>(seed))
                    : LoadBenchFrames(input, static_cast<uint64_t>(frames));
  if (!loaded.ok()) return Fail(loaded.status());
  const PlaneDtype planes = plane_dtype == "uint8"     ? PlaneDtype::kUint8
                            : plane_dtype == "float16" ? PlaneDtype::kFloat16
                                                       : PlaneDtype::kFloat32;
  if (parser.IsSet("plane-dtype")) {
    if (absl::Status s = SetPlaneDtype(planes, loaded->requests); !s.ok()) return Fail(s);
  }
  const v1::PlaneDtype probability = probability_dtype == "float32"   ? v1::PLANE_DTYPE_FLOAT32
                                     : probability_dtype == "float16" ? v1::PLANE_DTYPE_FLOAT16
                                                                      : v1::PLANE_DTYPE_UINT8;
  for (v1::InferenceRequest& r : loaded->requests) {
    r.set_model_name(model);
    r.set_omit_probability(omit_probability);
    r.set_probability_dtype(probability);
  }
  const std::string sent_planes =
      input.empty() || parser.IsSet("plane-dtype") ? plane_dtype : "recorded";
  const std::string answer_plane = omit_probability ? "omitted" : probability_dtype;
  std::vector<client::DogClient> clients;
  for (int64_t k = 0; k < connections; ++k) {
    client::ClientOptions options = ToClientOptions(client_flags);
    options.own_connection = connections > 1;
    auto client = client::DogClient::Connect(client_flags.server, options);
    if (!client.ok()) return Fail(client.status());
    clients.push_back(*std::move(client));
  }
  std::unique_ptr<BenchSharedMemory> shm;
  if (shared_memory) {
    const double most = *std::max_element(levels->begin(), levels->end());
    auto created =
        BenchSharedMemory::Create(clients.front(), &loaded->requests, static_cast<int>(most));
    if (!created.ok()) return Fail(created.status());
    shm = *std::move(created);
  }
  const double request_bytes = MeanRequestBytes(loaded->requests);
  const double plane_bytes = shm == nullptr ? 0.0
                                            : static_cast<double>(shm->plane_bytes()) /
                                                  static_cast<double>(loaded->requests.size());
  if (shm != nullptr) {
    std::printf(
        "request: %.0f bytes per frame through gRPC, %.0f plane bytes (%s) in shared memory "
        "'%s'; answers' cell data in shared memory (probability plane: %s)\n",
        request_bytes, plane_bytes, sent_planes.c_str(), shm->region().name().c_str(),
        answer_plane.c_str());
  } else {
    std::printf("request: %.0f bytes per frame (%s planes); response probability plane: %s\n",
                request_bytes, sent_planes.c_str(), answer_plane.c_str());
  }
  LoadSettings load;
  load.task = task == "segment"  ? v1::TASK_SEGMENT
              : task == "orient" ? v1::TASK_ORIENT
                                 : v1::TASK_BASELINE;
  load.stream = stream;
  load.serialize_per_call = serialize_per_call;
  load.shared_memory = shm.get();
  load.deadline = std::chrono::milliseconds(client_flags.deadline_ms);
  nlohmann::json report = {{"format", "dogctl-bench"},
                           {"version", 1},
                           {"server", client_flags.server},
                           {"task", task},
                           {"model", model},
                           {"mode", stream ? "stream" : "unary"},
                           {"connections", stream ? 1 : connections},
                           {"frames", loaded->requests.size()},
                           {"plane_dtype", sent_planes},
                           {"probability_dtype", answer_plane},
                           {"request_bytes", request_bytes},
                           {"shared_memory", shm != nullptr},
                           {"shared_memory_plane_bytes", plane_bytes},
                           {"source", input.empty() ? "generated " + generate : input}};

  if (replay) {
    auto result = RunReplayBench(clients.front(), loaded->requests, loaded->timestamps_us, load,
                                 miss_ms, static_cast<int>(max_outstanding));
    if (!result.ok()) return Fail(result.status());
    std::fputs(FormatReplayBench(*result).c_str(), stdout);
    report["replay"] = ReplayBenchJson(*result);
  } else {
    SweepSettings sweep{warmup,
                        window_ms / 1000.0,
                        stability,
                        static_cast<int>(stability_windows),
                        static_cast<int>(max_windows),
                        static_cast<int>(max_outstanding)};
    std::vector<StepResult> steps;
    nlohmann::json steps_json = nlohmann::json::array();
    for (double level : *levels) {
      StepSpec spec;
      spec.mode = rates.empty() ? StepSpec::Mode::kClosed : StepSpec::Mode::kOpen;
      spec.concurrency = static_cast<int>(level);
      spec.rate = level;
      spec.seed = static_cast<uint64_t>(seed);
      spec.max_outstanding = sweep.max_outstanding;
      const std::string name =
          rates.empty() ? absl::StrCat("concurrency ", level) : absl::StrCat("rate ", level);
      auto step = RunMeasuredStep(clients, loaded->requests, load, spec, sweep, name);
      if (!step.ok()) return Fail(step.status());
      steps.push_back(*step);
      steps_json.push_back(StepJson(*step));
    }
    std::fputs(BenchTable(steps).c_str(), stdout);
    report["settings"] = {{"warmup_s", warmup},
                          {"window_ms", window_ms},
                          {"stability_percent", stability},
                          {"stability_windows", stability_windows},
                          {"max_windows", max_windows}};
    report["steps"] = steps_json;
    if (!csv.empty()) {
      if (absl::Status s = io::WriteFileAtomic(csv, BenchCsv(steps)); !s.ok()) return Fail(s);
    }
    if (!plot.empty()) {
      auto png = BenchPlotPng(steps, absl::StrCat("dogctl bench: ", task, stream ? " (stream)" : "",
                                                  " on ", client_flags.server));
      if (!png.ok()) return Fail(png.status());
      if (absl::Status s = io::WriteFileAtomic(plot, *png); !s.ok()) return Fail(s);
    }
  }
  if (!json_out.empty()) {
    if (absl::Status s = io::WriteFileAtomic(json_out, report.dump(1) + "\n"); !s.ok())
      return Fail(s);
  }
  return 0;
}

}  // namespace dog::dogctl
