// Host (CPU) implementation of the steps around the network (DESIGN §5 frame path). The CUDA
// backend has kernels with the same contract (cuda/frame_kernels.h); tests compare the two.
#ifndef DOG_CORE_ENGINE_FRAME_PATH_H_
#define DOG_CORE_ENGINE_FRAME_PATH_H_

#include <array>
#include <span>
#include <vector>

#include "absl/status/status.h"
#include "core/engine/backend.h"
#include "core/grid/encoding.h"
#include "core/grid/grid.h"

namespace dog::engine {

// The encoding of a cell that carries no information (m(O) = m(F) = 0, no velocity): the value
// the padding outside the grid gets, so that the border looks like unknown space to the network.
std::array<float, kEncodedChannels> PaddingValue(const InputEncoding& encoding);

// Encodes `grid` with `encoding` into the planar 3 x padded_rows x padded_cols buffer `out`
// (grid at the top-left, the rest PaddingValue). Runs on the calling thread's OpenMP team.
absl::Status EncodePadded(const Grid& grid, const InputEncoding& encoding, int padded_rows,
                          int padded_cols, std::span<float> out);

// Everything after the network for one frame. `scores` is classes x H x W (probabilities or
// logits, per `are_probabilities`); sin/cos are 1 x H x W or empty. H, W are the padded sizes;
// the grid's rows x cols at the top-left are kept.
struct NetworkPlanes {
  std::span<const float> scores;
  int classes = 0;
  bool are_probabilities = true;
  std::span<const float> sin;
  std::span<const float> cos;
  int height = 0;
  int width = 0;
};
// Runs on the calling thread's OpenMP team (rows in parallel).
void Postprocess(const NetworkPlanes& planes, const Grid& grid, const ModelDescription& desc,
                 const FrameOptions& options, FrameResult& result);

// Single-cell rules, shared with the CUDA kernels' reference tests.
inline CellLabel RefineCell(float p_dynamic, float betp_occupied, float decision_threshold,
                            float occupancy_threshold) {
  if (betp_occupied < occupancy_threshold) return CellLabel::kFreeOrUnknown;
  return p_dynamic >= decision_threshold ? CellLabel::kDynamic : CellLabel::kStatic;
}
// atan2(s, c) mapped into (-pi, pi], within 4e-7 rad of the exact angle (a polynomial, not the
// C library: the frame path decodes every cell of every frame).
float DecodeAngle(float s, float c);
// DecodeAngle of every element: out[i] = DecodeAngle(s[i], c[i]) for i < the shortest size.
// Vectorised (AVX-512, AVX2 or SSE2, whichever the CPU has).
void DecodeAngles(std::span<const float> s, std::span<const float> c, std::span<float> out);

}  // namespace dog::engine

#endif  // DOG_CORE_ENGINE_FRAME_PATH_H_
