#include "sim/filter/particle_ops.h"

#include <algorithm>
#include <cmath>

namespace dog::sim {

void CountingSortByCell(const ParticleArrays& in, int32_t cells, ParticleArrays& out,
                        std::vector<int32_t>& cell_start, std::vector<int32_t>& scratch,
                        ThreadPool& pool) {
  const int64_t n = static_cast<int64_t>(in.size());
  const int buckets = cells + 1;  // + off-grid bucket
  // A stable counting sort's output is unique, so any contiguous chunking gives the same result:
  // one chunk per thread.
  const int tasks = pool.threads();
  scratch.assign(static_cast<size_t>(tasks) * buckets, 0);
  pool.ParallelFor(n, tasks, [&](int t, int64_t b, int64_t e) {
    int32_t* hist = scratch.data() + static_cast<size_t>(t) * buckets;
    const int32_t* cell = in.cell.data();
    for (int64_t i = b; i < e; ++i) ++hist[cell[i]];
  });
  // Exclusive offsets: bucket-major, then chunk.
  cell_start.resize(buckets + 1);
  int32_t running = 0;
  for (int c = 0; c < buckets; ++c) {
    cell_start[c] = running;
    for (int t = 0; t < tasks; ++t) {
      int32_t& h = scratch[static_cast<size_t>(t) * buckets + c];
      const int32_t count = h;
      h = running;
      running += count;
    }
  }
  cell_start[buckets] = running;
  out.Resize(n, /*with_cell=*/false);
  pool.ParallelFor(n, tasks, [&](int t, int64_t b, int64_t e) {
    int32_t* pos = scratch.data() + static_cast<size_t>(t) * buckets;
    for (int64_t i = b; i < e; ++i) {
      const int32_t d = pos[in.cell[i]]++;
      out.x[d] = in.x[i];
      out.y[d] = in.y[i];
      out.vx[d] = in.vx[i];
      out.vy[d] = in.vy[i];
      out.w[d] = in.w[i];
    }
  });
}

double SystematicResample(const ParticleArrays& a, int64_t a_count, const ParticleArrays& b,
                          int64_t b_count, int64_t n, double offset, ParticleArrays& out,
                          ThreadPool& pool) {
  const int64_t total_src = a_count + b_count;
  out.Resize(n, /*with_cell=*/true);
  auto weight_at = [&](int64_t i) -> float { return i < a_count ? a.w[i] : b.w[i - a_count]; };
  // Pass 1: per-chunk weight sums (fixed chunking -> reproducible).
  std::vector<double> chunk_sum(kReductionChunks, 0.0);
  pool.ParallelFor(total_src, kReductionChunks, [&](int t, int64_t s, int64_t e) {
    double acc = 0.0;
    for (int64_t i = s; i < e; ++i) acc += weight_at(i);
    chunk_sum[t] = acc;
  });
  std::vector<double> chunk_begin(kReductionChunks + 1, 0.0);
  for (int t = 0; t < kReductionChunks; ++t) chunk_begin[t + 1] = chunk_begin[t] + chunk_sum[t];
  const double total = chunk_begin[kReductionChunks];
  if (!(total > 0.0)) {
    // Nothing to draw from: keep states cycled from `a` with weight 0.
    const int64_t a_size = static_cast<int64_t>(a.size());
    pool.ParallelFor(n, kReductionChunks, [&](int, int64_t s, int64_t e) {
      for (int64_t j = s; j < e && a_size > 0; ++j) {
        const int64_t k = j % a_size;
        out.x[j] = a.x[k];
        out.y[j] = a.y[k];
        out.vx[j] = a.vx[k];
        out.vy[j] = a.vy[k];
        out.w[j] = 0.0f;
      }
    });
    return 0.0;
  }
  const double step = total / static_cast<double>(n);
  const float new_w = static_cast<float>(step);
  // Output j samples position (j + offset) * step; chunk t owns the j whose position falls in
  // [chunk_begin[t], chunk_begin[t + 1]).
  auto first_j = [&](double cum) {
    const double j = std::ceil(cum / step - offset);
    return std::clamp<int64_t>(static_cast<int64_t>(j), 0, n);
  };
  pool.ParallelFor(total_src, kReductionChunks, [&](int t, int64_t s, int64_t e) {
    int64_t j = first_j(chunk_begin[t]);
    const int64_t j_end = t + 1 == kReductionChunks ? n : first_j(chunk_begin[t + 1]);
    double cum = chunk_begin[t];
    int64_t i = s;
    while (j < j_end && i < e) {
      const double u = (static_cast<double>(j) + offset) * step;
      const double next = cum + weight_at(i);
      if (u >= next && i + 1 < e) {
        cum = next;
        ++i;
        continue;
      }
      const bool in_a = i < a_count;
      const ParticleArrays& src = in_a ? a : b;
      const int64_t k = in_a ? i : i - a_count;
      out.x[j] = src.x[k];
      out.y[j] = src.y[k];
      out.vx[j] = src.vx[k];
      out.vy[j] = src.vy[k];
      out.w[j] = new_w;
      ++j;
    }
  });
  return total;
}

}  // namespace dog::sim
