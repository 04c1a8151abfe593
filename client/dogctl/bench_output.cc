#include "client/dogctl/bench_output.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/dogctl/dog_render.h"
#include "client/dogctl/line_plot.h"

namespace dog::dogctl {
namespace {

double ComputeInput(const ServerStages& s) { return s.decode_us + s.preprocess_us; }
double ComputeOutput(const ServerStages& s) { return s.postprocess_us + s.encode_us; }

double NetworkUs(const WindowStats& w) {
  const double client = std::max(0.0, w.send_us) + std::max(0.0, w.recv_us);
  return std::max(0.0, w.avg_us - client - w.server.total_us);
}

std::string ErrorsText(const WindowStats& w) {
  std::vector<std::string> parts;
  for (const auto& [code, n] : w.errors) parts.push_back(absl::StrCat(code, " ", n));
  return parts.empty() ? "-" : absl::StrJoin(parts, ", ");
}

std::string Micros(double v) { return v < 0 ? "" : absl::StrFormat("%.0f", v); }

}  // namespace

std::string BenchTable(const std::vector<StepResult>& steps) {
  std::string out = absl::StrFormat("%-12s %10s %9s %9s %9s %9s %9s %9s %9s %9s  %-6s %s\n", "step",
                                    "infer/s", "p50 ms", "p90 ms", "p95 ms", "p99 ms", "max ms",
                                    "send us", "recv us", "srv ms", "stable", "errors");
  for (const StepResult& s : steps) {
    const WindowStats& w = s.stats;
    absl::StrAppendFormat(
        &out, "%-12s %10.1f %9.2f %9.2f %9.2f %9.2f %9.2f %9s %9s %9.2f  %-6s %s\n",
        s.open_loop ? absl::StrFormat("rate %.4g", s.level) : absl::StrFormat("conc %.0f", s.level),
        w.throughput, w.p50_us / 1e3, w.p90_us / 1e3, w.p95_us / 1e3, w.p99_us / 1e3,
        w.max_us / 1e3, w.send_us < 0 ? "-" : Micros(w.send_us),
        w.recv_us < 0 ? "-" : Micros(w.recv_us), w.server.total_us / 1e3, s.stable ? "yes" : "no",
        ErrorsText(w));
  }
  return out;
}

std::string BenchCsv(const std::vector<StepResult>& steps) {
  const bool open_loop = !steps.empty() && steps.front().open_loop;
  std::string out = absl::StrCat(
      open_loop ? "Request Rate" : "Concurrency",
      ",Inferences/Second,Client Send,Network+Server Send/Recv,Server Queue,Server Compute Input,"
      "Server Compute Infer,Server Compute Output,Client Recv,p50 latency,p90 latency,p95 latency,"
      "p99 latency,Avg latency,Max latency,Server Total,Requests,Errors,Stable\n");
  for (const StepResult& s : steps) {
    const WindowStats& w = s.stats;
    uint64_t errors = 0;
    for (const auto& [code, n] : w.errors) errors += n;
    absl::StrAppend(&out, absl::StrFormat("%g", s.level), ",",
                    absl::StrFormat("%.2f", w.throughput), ",", Micros(w.send_us), ",",
                    Micros(NetworkUs(w)), ",", Micros(w.server.queue_us), ",",
                    Micros(ComputeInput(w.server)), ",", Micros(w.server.infer_us), ",",
                    Micros(ComputeOutput(w.server)), ",", Micros(w.recv_us), ",", Micros(w.p50_us),
                    ",", Micros(w.p90_us), ",", Micros(w.p95_us), ",", Micros(w.p99_us), ",",
                    Micros(w.avg_us), ",", Micros(w.max_us), ",", Micros(w.server.total_us), ",",
                    w.requests, ",", errors, ",", s.stable ? "1" : "0", "\n");
  }
  return out;
}

nlohmann::json StepJson(const StepResult& s) {
  const WindowStats& w = s.stats;
  auto opt = [](double v) { return v < 0 ? nlohmann::json(nullptr) : nlohmann::json(v); };
  nlohmann::json step = {{"stable", s.stable},
                         {"windows", s.windows},
                         {"duration_s", w.duration_s},
                         {"requests", w.requests},
                         {"ok", w.ok},
                         {"throughput_per_s", w.throughput},
                         {"latency_us",
                          {{"p50", w.p50_us},
                           {"p90", w.p90_us},
                           {"p95", w.p95_us},
                           {"p99", w.p99_us},
                           {"max", w.max_us},
                           {"avg", w.avg_us}}},
                         {"errors", w.errors},
                         {"client_send_us", opt(w.send_us)},
                         {"client_recv_us", opt(w.recv_us)},
                         {"network_us", NetworkUs(w)},
                         {"response_bytes", w.response_bytes},
                         {"server_us",
                          {{"decode", w.server.decode_us},
                           {"queue", w.server.queue_us},
                           {"preprocess", w.server.preprocess_us},
                           {"infer", w.server.infer_us},
                           {"postprocess", w.server.postprocess_us},
                           {"encode", w.server.encode_us},
                           {"total", w.server.total_us}}}};
  if (s.open_loop) {
    step["request_rate"] = s.level;
  } else {
    step["concurrency"] = static_cast<int>(s.level);
  }
  return step;
}

absl::StatusOr<std::string> BenchPlotPng(const std::vector<StepResult>& steps,
                                         const std::string& title) {
  LinePlot plot;
  plot.title = title;
  plot.x_label = "throughput (inferences/s)";
  plot.y_label = "latency (ms)";
  const char* names[] = {"p50", "p90", "p99"};
  for (int k = 0; k < 3; ++k) {
    PlotSeries series{names[k], {}, {}, true};
    for (const StepResult& s : steps) {
      if (s.stats.ok == 0) continue;
      series.x.push_back(s.stats.throughput);
      const double v = k == 0 ? s.stats.p50_us : k == 1 ? s.stats.p90_us : s.stats.p99_us;
      series.y.push_back(v / 1e3);
    }
    plot.series.push_back(std::move(series));
  }
  auto image = DrawLinePlot(plot);
  if (!image.ok()) return image.status();
  return render::EncodePng(*image);
}

}  // namespace dog::dogctl
