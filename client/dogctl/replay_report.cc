#include "client/dogctl/replay_report.h"

#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"

namespace dog::dogctl {

void ReplayReport::Add(const absl::Status& status, double latency) {
  ++frames_done;
  if (status.ok()) {
    ++frames_ok;
    latency_ms.Add(latency);
    return;
  }
  ++errors[absl::StatusCodeToString(status.code())];
  if (first_error.empty()) first_error = status.ToString();
}

std::string FormatReplaySummary(ReplayReport& report) {
  std::string out = absl::StrFormat("frames:   %d of %d (%d ok, %d errors)\n", report.frames_done,
                                    report.frames_total, report.frames_ok, report.error_count());
  if (!report.errors.empty()) {
    std::vector<std::string> parts;
    for (const auto& [code, count] : report.errors) parts.push_back(absl::StrCat(code, " ", count));
    absl::StrAppend(&out, "errors:   ", absl::StrJoin(parts, ", "), "\n");
    absl::StrAppend(&out, "first error: ", report.first_error, "\n");
  }
  const double fps = report.elapsed_s > 0 ? report.frames_done / report.elapsed_s : 0.0;
  absl::StrAppendFormat(&out, "rate:     %.1f fps over %.2f s\n", fps, report.elapsed_s);
  if (report.latency_ms.count() > 0) {
    absl::StrAppendFormat(&out,
                          "latency:  p50 %.2f ms  p90 %.2f ms  p99 %.2f ms  max %.2f ms  "
                          "(client, %d OK frames)\n",
                          report.latency_ms.Quantile(50), report.latency_ms.Quantile(90),
                          report.latency_ms.Quantile(99), report.latency_ms.Max(),
                          report.latency_ms.count());
  } else {
    absl::StrAppend(&out, "latency:  no OK frames\n");
  }
  return out;
}

}  // namespace dog::dogctl
