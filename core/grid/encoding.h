// The thesis' CNN input encodings (§3.1.1, combinations 1-5, channel order B-G-R) with the range
// [-t, t] and optional 8-bit discretisation (§3.1.2).
//
//   1: Occ_free    - v_x            - v_y
//   2: Occ_free    - v_x,norm       - v_y,norm
//   3: Occ_nonfree - v_x,norm       - v_y,norm
//   4: Occ_free    - v_overall      - Var_overall
//   5: Occ_free    - v_overall      - m
//
// Occ_free = BetP(O) in [0, 1]. Occ_nonfree = occupancy without free-space information: 0.5 +
// m(O) / 2 in [0.5, 1]. v_overall = |v| = sqrt(vx^2 + vy^2). Var_overall = Var(vx) + 2 Cov +
// Var(vy) (eq. 3.3). m = Mahalanobis distance. Channels 2 and 3 are clipped to [-t, t].
//
// Output scale: each channel is mapped to [0, 1] (occupancy as is, clamped to [0, 1] against mass
// tolerances; the others as (clip(x, -t, t) + t) / (2t), all channels clipped, computed in float
// in that order). With discretize_8bit the value is then rounded to k / 255 (k = x * 255 rounded
// half to even, then divided by 255.0f), exactly as an 8-bit image scaled back by 1/255 would
// be — the network sees the same numbers whichever path produced them. Clipping uses fmin/fmax
// semantics (NaN -> lower bound); Mahalanobis distance is MahalanobisSquared (derived.h) then
// sqrt. Implementations on other devices must follow EncodeCell (encoding.cc) operation by
// operation.
#ifndef DOG_CORE_GRID_ENCODING_H_
#define DOG_CORE_GRID_ENCODING_H_

#include <cstddef>
#include <span>

#include "absl/status/status.h"
#include "core/grid/grid.h"

namespace dog {

struct InputEncoding {
  int combination = 1;    // 1..5
  float range_t = 10.0f;  // t > 0
  bool discretize_8bit = true;
};
inline constexpr int kEncodedChannels = 3;

// INVALID_ARGUMENT unless combination in 1..5 and range_t finite and > 0.
absl::Status CheckEncoding(const InputEncoding& encoding);

// Writes the encoding as planar CHW float32: out[ch * cells + i], ch = 0 (B), 1 (G), 2 (R).
// `out` must have kEncodedChannels * grid.cell_count() elements.
absl::Status EncodeInput(const Grid& grid, const InputEncoding& encoding, std::span<float> out);

// EncodeInput of the rows [row_begin, row_end) into a strided planar buffer (a padded network
// input, or one thread's share of it): cell (r, c) goes to
// out[ch * plane_stride + r * row_stride + c]; nothing else is written. INVALID_ARGUMENT for a bad
// encoding, a row range outside the grid, row_stride < cols, plane_stride < row_end * row_stride
// or an `out` too small. Vectorised (AVX-512, AVX2 or SSE2); thread-safe for disjoint rows.
absl::Status EncodeInputRows(const Grid& grid, const InputEncoding& encoding, int row_begin,
                             int row_end, std::size_t row_stride, std::size_t plane_stride,
                             std::span<float> out);

// Single-cell form of EncodeInput, shared by every implementation of the encoding (CPU, CUDA
// reference checks, tests). Writes 3 values (B, G, R); all 0 when CheckEncoding would fail.
// Thread-safe (pure).
void EncodeCell(float occ, float free, float vx, float vy, float var_vx, float var_vy, float cov,
                const InputEncoding& encoding, float out[kEncodedChannels]);

}  // namespace dog

#endif  // DOG_CORE_GRID_ENCODING_H_
