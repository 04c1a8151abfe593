#include "core/grid/encoding.h"

#include <cmath>
#include <cstddef>

#include "absl/strings/str_cat.h"
#include "core/grid/derived.h"
#include "core/grid/internal/cell_math.h"
#include "core/grid/vector_clones.h"

namespace dog {
namespace {

// fmax-then-fmin semantics, written as compare-selects (one maxps + minps; std::fmin/fmax do not
// vectorise): a NaN input goes to the lower bound instead of propagating, like CUDA's
// fminf(fmaxf(x, lo), hi), so every implementation agrees on degenerate input too.
float Clamp(float x, float lo, float hi) {
  const float above = x > lo ? x : lo;
  return above < hi ? above : hi;
}

// k / 255 with k = round-half-even(x * 255), x in [0, 1]. Adding and removing 2^23 rounds in the
// default rounding mode exactly as nearbyint/rintf would for 0 <= x * 255 <= 255 (and, unlike
// std::nearbyint without SSE4.1, is not a library call).
float Quantize8(float x) { return ((x * 255.0f + 0x1p23f) - 0x1p23f) / 255.0f; }

// The one definition of the encoding; EncodeCell and EncodeInput both instantiate it. Forced
// inline so the plane loop vectorises.
template <int kCombination, bool kDiscretize>
[[gnu::always_inline]] inline void EncodeCellImpl(float occ, float free_mass, float vx, float vy,
                                                  float var_vx, float var_vy, float cov, float t,
                                                  float& out_b, float& out_g, float& out_r) {
  float b;
  float g;
  float r;
  if constexpr (kCombination == 3) {
    b = 0.5f + 0.5f * occ;  // Occ_nonfree
  } else {
    b = PignisticOccupancy(occ, free_mass);  // Occ_free
  }
  if constexpr (kCombination == 1) {
    g = vx;
    r = vy;
  } else if constexpr (kCombination == 2 || kCombination == 3) {
    g = internal::NormalizedVelocity(vx, var_vx);
    r = internal::NormalizedVelocity(vy, var_vy);
  } else {
    g = std::sqrt(vx * vx + vy * vy);  // v_overall
    if constexpr (kCombination == 4) {
      r = var_vx + 2.0f * cov + var_vy;  // Var_overall (eq. 3.3)
    } else {
      r = std::sqrt(internal::MahalanobisSquared(vx, vy, var_vx, var_vy, cov,
                                                 kSingularDeterminant));  // m
    }
  }
  const float two_t = 2.0f * t;
  b = Clamp(b, 0.0f, 1.0f);
  g = (Clamp(g, -t, t) + t) / two_t;
  r = (Clamp(r, -t, t) + t) / two_t;
  if constexpr (kDiscretize) {
    b = Quantize8(b);
    g = Quantize8(g);
    r = Quantize8(r);
  }
  out_b = b;
  out_g = g;
  out_r = r;
}

// The row loop, with __restrict parameters: the output never aliases the grid's planes
// (distinct allocations), which lets the compiler vectorise without 21 runtime alias checks.
// Forced inline into EncodeSpan, which is compiled once per instruction set.
template <int kCombination, bool kDiscretize>
[[gnu::always_inline]] inline void EncodeLoop(
    std::size_t n, float t, const float* __restrict occ, const float* __restrict free_mass,
    const float* __restrict vx, const float* __restrict vy, const float* __restrict var_x,
    const float* __restrict var_y, const float* __restrict cov, float* __restrict b,
    float* __restrict g, float* __restrict r) {
  for (std::size_t i = 0; i < n; ++i) {
    EncodeCellImpl<kCombination, kDiscretize>(occ[i], free_mass[i], vx[i], vy[i], var_x[i],
                                              var_y[i], cov[i], t, b[i], g[i], r[i]);
  }
}

// The 7 input channels of n consecutive cells, in Channel order.
struct CellSpan {
  const float* in[kNumChannels];
  std::size_t n;
};

// Encodes `cells` into b, g, r for a checked encoding.
DOG_VECTOR_CLONES void EncodeSpan(const InputEncoding& e, const CellSpan& cells, float* b, float* g,
                                  float* r) {
  const float t = e.range_t;
  const float* const* in = cells.in;
  const std::size_t n = cells.n;
#define DOG_ENCODE_CASE(k)                                                                  \
  case k:                                                                                   \
    if (e.discretize_8bit) {                                                                \
      EncodeLoop<k, true>(n, t, in[0], in[1], in[2], in[3], in[4], in[5], in[6], b, g, r);  \
    } else {                                                                                \
      EncodeLoop<k, false>(n, t, in[0], in[1], in[2], in[3], in[4], in[5], in[6], b, g, r); \
    }                                                                                       \
    return;
  switch (e.combination) {
    DOG_ENCODE_CASE(1)
    DOG_ENCODE_CASE(2)
    DOG_ENCODE_CASE(3)
    DOG_ENCODE_CASE(4)
    DOG_ENCODE_CASE(5)
    default:
      return;
  }
#undef DOG_ENCODE_CASE
}

template <int kCombination, bool kDiscretize>
void EncodeOneCell(float occ, float free_mass, float vx, float vy, float var_vx, float var_vy,
                   float cov, float t, float out[kEncodedChannels]) {
  EncodeCellImpl<kCombination, kDiscretize>(occ, free_mass, vx, vy, var_vx, var_vy, cov, t, out[0],
                                            out[1], out[2]);
}

// Dispatch table indexed [combination - 1][discretize_8bit] (constant, not mutable state).
using CellFn = void (*)(float, float, float, float, float, float, float, float, float*);
constexpr CellFn kCellFns[5][2] = {
    {&EncodeOneCell<1, false>, &EncodeOneCell<1, true>},
    {&EncodeOneCell<2, false>, &EncodeOneCell<2, true>},
    {&EncodeOneCell<3, false>, &EncodeOneCell<3, true>},
    {&EncodeOneCell<4, false>, &EncodeOneCell<4, true>},
    {&EncodeOneCell<5, false>, &EncodeOneCell<5, true>},
};

}  // namespace

absl::Status CheckEncoding(const InputEncoding& encoding) {
  if (encoding.combination < 1 || encoding.combination > 5) {
    return absl::InvalidArgumentError(
        absl::StrCat("encoding.combination: expected 1..5, got ", encoding.combination));
  }
  if (!std::isfinite(encoding.range_t) || !(encoding.range_t > 0.0f)) {
    return absl::InvalidArgumentError(
        absl::StrCat("encoding.range_t: expected a finite value > 0, got ", encoding.range_t));
  }
  return absl::OkStatus();
}

absl::Status EncodeInput(const Grid& grid, const InputEncoding& encoding, std::span<float> out) {
  if (absl::Status status = CheckEncoding(encoding); !status.ok()) return status;
  const std::size_t expected = kEncodedChannels * grid.cell_count();
  if (out.size() != expected) {
    return absl::InvalidArgumentError(absl::StrCat("encoded input: expected ", expected,
                                                   " floats (3 x ", grid.rows(), " x ", grid.cols(),
                                                   "), got ", out.size()));
  }
  // The planes are contiguous: one span of all cells per channel.
  return EncodeInputRows(grid, encoding, 0, grid.rows(), grid.cols(), grid.cell_count(), out);
}

absl::Status EncodeInputRows(const Grid& grid, const InputEncoding& encoding, int row_begin,
                             int row_end, std::size_t row_stride, std::size_t plane_stride,
                             std::span<float> out) {
  if (absl::Status status = CheckEncoding(encoding); !status.ok()) return status;
  const std::size_t cols = static_cast<std::size_t>(grid.cols());
  if (row_begin < 0 || row_end > grid.rows() || row_begin > row_end || row_stride < cols ||
      plane_stride < static_cast<std::size_t>(row_end) * row_stride) {
    return absl::InvalidArgumentError(
        absl::StrCat("encoded rows: rows [", row_begin, ", ", row_end, ") with row stride ",
                     row_stride, " and plane stride ", plane_stride, " do not fit a ", grid.rows(),
                     " x ", grid.cols(), " grid"));
  }
  if (row_begin == row_end) return absl::OkStatus();
  const std::size_t needed = (kEncodedChannels - 1) * plane_stride +
                             static_cast<std::size_t>(row_end - 1) * row_stride + cols;
  if (out.size() < needed) {
    return absl::InvalidArgumentError(absl::StrCat("encoded rows: output of ", out.size(),
                                                   " floats, expected at least ", needed));
  }
  auto encode = [&](std::size_t first_cell, std::size_t n, std::size_t at) {
    CellSpan cells{{}, n};
    for (int ch = 0; ch < kNumChannels; ++ch) {
      cells.in[ch] = grid.plane(static_cast<Channel>(ch)).data() + first_cell;
    }
    EncodeSpan(encoding, cells, out.data() + at, out.data() + plane_stride + at,
               out.data() + 2 * plane_stride + at);
  };
  if (row_stride == cols) {  // the rows are contiguous in the output too: one span
    const std::size_t first = static_cast<std::size_t>(row_begin) * cols;
    encode(first, static_cast<std::size_t>(row_end - row_begin) * cols, first);
    return absl::OkStatus();
  }
  for (int r = row_begin; r < row_end; ++r) {
    encode(static_cast<std::size_t>(r) * cols, cols, static_cast<std::size_t>(r) * row_stride);
  }
  return absl::OkStatus();
}

void EncodeCell(float occ, float free, float vx, float vy, float var_vx, float var_vy, float cov,
                const InputEncoding& encoding, float out[kEncodedChannels]) {
  if (encoding.combination >= 1 && encoding.combination <= 5) {
    kCellFns[encoding.combination - 1][encoding.discretize_8bit ? 1 : 0](
        occ, free, vx, vy, var_vx, var_vy, cov, encoding.range_t, out);
    return;
  }
  // Unchecked encoding (CheckEncoding fails): defined output rather than garbage.
  out[0] = out[1] = out[2] = 0.0f;
}

}  // namespace dog
