#include "client/dogctl/bench_stats.h"

#include <cmath>

#include "client/dogctl/latency_stats.h"

namespace dog::dogctl {

WindowStats Summarize(std::span<const Sample> samples, double duration_s) {
  WindowStats w;
  w.duration_s = duration_s;
  LatencyStats latency;
  double send = 0, recv = 0;
  uint64_t send_n = 0, recv_n = 0;
  for (const Sample& s : samples) {
    ++w.requests;
    if (s.code != "OK") {
      ++w.errors[s.code];
      continue;
    }
    ++w.ok;
    latency.Add(s.latency_us);
    if (s.send_us >= 0) {
      send += s.send_us;
      ++send_n;
    }
    if (s.recv_us >= 0) {
      recv += s.recv_us;
      ++recv_n;
    }
    w.server.decode_us += s.server.decode_us;
    w.server.queue_us += s.server.queue_us;
    w.server.preprocess_us += s.server.preprocess_us;
    w.server.infer_us += s.server.infer_us;
    w.server.postprocess_us += s.server.postprocess_us;
    w.server.encode_us += s.server.encode_us;
    w.server.total_us += s.server.total_us;
    w.response_bytes += s.response_bytes;
  }
  w.throughput = duration_s > 0 ? static_cast<double>(w.ok) / duration_s : 0.0;
  if (w.ok > 0) {
    w.p50_us = latency.Quantile(50);
    w.p90_us = latency.Quantile(90);
    w.p95_us = latency.Quantile(95);
    w.p99_us = latency.Quantile(99);
    w.max_us = latency.Max();
    w.avg_us = latency.Mean();
    const double k = static_cast<double>(w.ok);
    for (double* v :
         {&w.server.decode_us, &w.server.queue_us, &w.server.preprocess_us, &w.server.infer_us,
          &w.server.postprocess_us, &w.server.encode_us, &w.server.total_us, &w.response_bytes}) {
      *v /= k;
    }
  }
  if (send_n > 0) w.send_us = send / static_cast<double>(send_n);
  if (recv_n > 0) w.recv_us = recv / static_cast<double>(recv_n);
  return w;
}

bool IsStable(std::span<const WindowStats> history, int windows, double percent) {
  if (windows < 1 || history.size() < static_cast<std::size_t>(windows)) return false;
  const auto last = history.subspan(history.size() - static_cast<std::size_t>(windows));
  double throughput = 0, p99 = 0;
  for (const WindowStats& w : last) {
    if (w.ok == 0) return false;
    throughput += w.throughput;
    p99 += w.p99_us;
  }
  throughput /= windows;
  p99 /= windows;
  const double f = percent / 100.0;
  for (const WindowStats& w : last) {
    if (std::abs(w.throughput - throughput) > f * throughput) return false;
    if (std::abs(w.p99_us - p99) > f * p99) return false;
  }
  return true;
}

double PoissonArrivals::NextGapSeconds() {
  const uint64_t bits = rng_() >> 11;                            // 53 bits
  const double u = (static_cast<double>(bits) + 1.0) * 0x1p-53;  // (0, 1]
  return -std::log(u) / rate_;
}

}  // namespace dog::dogctl
