#include "core/engine/frame_path.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "absl/strings/str_cat.h"
#include "core/grid/derived.h"
#include "core/grid/plane_codec.h"
#include "core/grid/vector_clones.h"

namespace dog::engine {

std::array<float, kEncodedChannels> PaddingValue(const InputEncoding& encoding) {
  std::array<float, kEncodedChannels> v{};
  EncodeCell(0.f, 0.f, 0.f, 0.f, 0.f, 0.f, 0.f, encoding, v.data());
  return v;
}

absl::Status EncodePadded(const Grid& grid, const InputEncoding& encoding, int padded_rows,
                          int padded_cols, std::span<float> out) {
  const int rows = grid.rows(), cols = grid.cols();
  const std::size_t plane = static_cast<std::size_t>(padded_rows) * padded_cols;
  if (rows > padded_rows || cols > padded_cols || out.size() != kEncodedChannels * plane) {
    return absl::InvalidArgumentError(absl::StrCat("cannot pad a ", rows, " x ", cols,
                                                   " grid into ", padded_rows, " x ", padded_cols));
  }
  if (absl::Status s = CheckEncoding(encoding); !s.ok()) return s;
  const auto pad = PaddingValue(encoding);
  const std::size_t stride = static_cast<std::size_t>(padded_cols);
  // Blocks of rows over the calling thread's OpenMP team (the one oneDNN runs on): each encodes
  // its grid rows straight into place and pads them and any rows below the grid.
  constexpr int kBlock = 16;
  const int blocks = (padded_rows + kBlock - 1) / kBlock;
#pragma omp parallel for schedule(static)
  for (int block = 0; block < blocks; ++block) {
    const int first = block * kBlock, last = std::min(padded_rows, first + kBlock);
    const int grid_last = std::min(last, rows);
    if (first < grid_last) {
      // Cannot fail: the encoding, the rows and the strides were checked above.
      EncodeInputRows(grid, encoding, first, grid_last, stride, plane, out).IgnoreError();
    }
    for (int ch = 0; ch < kEncodedChannels; ++ch) {
      float* dst = out.data() + ch * plane;
      for (int r = first; r < last; ++r) {
        const int from = r < rows ? cols : 0;
        std::fill(dst + r * stride + from, dst + (r + 1) * stride, pad[ch]);
      }
    }
  }
  return absl::OkStatus();
}

namespace {

// atan2 from Cephes' atanf: the ratio of the smaller to the larger magnitude (in [0, 1]) reduced
// to |u| <= tan(pi / 8), a degree-9 odd polynomial, then the octant restored by selects.
// Branch-free, so DecodeAngles' loop vectorises; NaN in gives NaN or a value in (-pi, pi].
[[gnu::always_inline]] inline float DecodeAngleInline(float s, float c) {
  constexpr float kPi = std::numbers::pi_v<float>;
  const float ax = std::fabs(c), ay = std::fabs(s);
  const float hi = ax > ay ? ax : ay, lo = ax > ay ? ay : ax;
  const float t = hi > 0.0f ? lo / hi : 0.0f;
  const bool reduce = t > 0.414213562f;  // tan(pi / 8)
  const float u = reduce ? (t - 1.0f) / (t + 1.0f) : t;
  const float z = u * u;
  float r = (((8.05374449538e-2f * z - 1.38776856032e-1f) * z + 1.99777106478e-1f) * z -
             3.33329491539e-1f) *
                z * u +
            u;
  r = reduce ? r + 0.25f * kPi : r;
  r = ay > ax ? 0.5f * kPi - r : r;
  r = c < 0.0f ? kPi - r : r;
  r = s < 0.0f ? -r : r;
  return r <= -kPi ? kPi : r;
}

}  // namespace

float DecodeAngle(float s, float c) { return DecodeAngleInline(s, c); }

DOG_VECTOR_CLONES void DecodeAngles(std::span<const float> s, std::span<const float> c,
                                    std::span<float> out) {
  const std::size_t n = std::min({s.size(), c.size(), out.size()});
  const float* sp = s.data();
  const float* cp = c.data();
  float* op = out.data();
  for (std::size_t i = 0; i < n; ++i) op[i] = DecodeAngleInline(sp[i], cp[i]);
}

void Postprocess(const NetworkPlanes& planes, const Grid& grid, const ModelDescription& desc,
                 const FrameOptions& options, FrameResult& result) {
  const int rows = grid.rows(), cols = grid.cols();
  const std::size_t cells = grid.cell_count();
  const std::size_t plane = static_cast<std::size_t>(planes.height) * planes.width;
  result.rows = rows;
  result.cols = cols;
  result.dynamic_probability.resize(cells);
  result.labels.resize(cells);
  const bool orient = options.want_orientation && !planes.sin.empty() && !planes.cos.empty();
  result.orientation.resize(orient ? cells : 0);
  const float threshold = options.decision_threshold.value_or(desc.decision_threshold);
  const auto occ = grid.plane(Channel::kOccMass);
  const auto free = grid.plane(Channel::kFreeMass);
  const int dyn = desc.dynamic_class;
  // Rows are independent: spread over the calling thread's OpenMP team.
#pragma omp parallel for schedule(static)
  for (int r = 0; r < rows; ++r) {
    const std::size_t src_row = static_cast<std::size_t>(r) * planes.width;
    const std::size_t dst_row = static_cast<std::size_t>(r) * cols;
    float* prob = result.dynamic_probability.data() + dst_row;
    if (planes.are_probabilities) {
      std::copy_n(planes.scores.data() + dyn * plane + src_row, cols, prob);
    } else {
      for (int c = 0; c < cols; ++c) {
        float m = -INFINITY;
        for (int k = 0; k < planes.classes; ++k)
          m = std::max(m, planes.scores[k * plane + src_row + c]);
        float sum = 0.f, mine = 0.f;
        for (int k = 0; k < planes.classes; ++k) {
          const float e = std::exp(planes.scores[k * plane + src_row + c] - m);
          sum += e;
          if (k == dyn) mine = e;
        }
        prob[c] = mine / sum;
      }
    }
    for (int c = 0; c < cols; ++c) {
      const float betp = PignisticOccupancy(occ[dst_row + c], free[dst_row + c]);
      result.labels[dst_row + c] =
          RefineCell(prob[c], betp, threshold, options.occupancy_threshold);
    }
    if (orient) {
      DecodeAngles(planes.sin.subspan(src_row, cols), planes.cos.subspan(src_row, cols),
                   std::span(result.orientation).subspan(dst_row, cols));
    }
  }
  if (options.want_probability_uint8) {
    result.dynamic_probability_uint8.resize(cells);
    EncodePlaneInto(result.dynamic_probability, PlaneDtype::kUint8, kUnitIntervalUint8.scale,
                    kUnitIntervalUint8.offset,
                    std::as_writable_bytes(std::span(result.dynamic_probability_uint8)));
  } else {
    result.dynamic_probability_uint8.clear();
  }
}

}  // namespace dog::engine
