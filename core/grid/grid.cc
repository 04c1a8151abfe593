#include "core/grid/grid.h"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace dog {

std::string_view ChannelName(Channel channel) {
  switch (channel) {
    case Channel::kOccMass:
      return "occ_mass";
    case Channel::kFreeMass:
      return "free_mass";
    case Channel::kVelX:
      return "vel_x";
    case Channel::kVelY:
      return "vel_y";
    case Channel::kVarVx:
      return "var_vx";
    case Channel::kVarVy:
      return "var_vy";
    case Channel::kCovVxy:
      return "cov_vxy";
  }
  return "unknown_channel";
}

namespace {

absl::Status CheckGeometry(const GridGeometry& geometry) {
  if (geometry.rows < 1 || geometry.rows > kMaxGridDim) {
    return absl::InvalidArgumentError(
        absl::StrCat("rows: expected 1..", kMaxGridDim, ", got ", geometry.rows));
  }
  if (geometry.cols < 1 || geometry.cols > kMaxGridDim) {
    return absl::InvalidArgumentError(
        absl::StrCat("cols: expected 1..", kMaxGridDim, ", got ", geometry.cols));
  }
  if (!std::isfinite(geometry.cell_size_m) || !(geometry.cell_size_m > 0.0f)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "cell_size_m: expected a finite value > 0 (metres), got ", geometry.cell_size_m));
  }
  if (!std::isfinite(geometry.origin_x_m)) {
    return absl::InvalidArgumentError(
        absl::StrCat("origin.x_m: expected a finite value (metres), got ", geometry.origin_x_m));
  }
  if (!std::isfinite(geometry.origin_y_m)) {
    return absl::InvalidArgumentError(
        absl::StrCat("origin.y_m: expected a finite value (metres), got ", geometry.origin_y_m));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<Grid> Grid::Create(const GridGeometry& geometry) {
  if (absl::Status s = CheckGeometry(geometry); !s.ok()) return s;
  return Grid(geometry, /*zero=*/true);
}

absl::StatusOr<Grid> Grid::CreateForOverwrite(const GridGeometry& geometry) {
  if (absl::Status s = CheckGeometry(geometry); !s.ok()) return s;
  return Grid(geometry, /*zero=*/false);
}

Grid::Grid(const GridGeometry& geometry, bool zero) : geometry_(geometry) {
  for (auto& plane : planes_.values) {
    if (zero) {
      plane.assign(geometry_.cell_count(), 0.0f);
    } else {
      plane.resize(geometry_.cell_count());
    }
  }
}

struct Grid::Pending {
  std::mutex mu;
  std::array<std::atomic<bool>, kNumChannels> waiting{};
};

Grid::Planes::Planes() = default;
Grid::Planes::~Planes() = default;
Grid::Planes::Planes(Planes&& other) noexcept = default;
Grid::Planes& Grid::Planes::operator=(Planes&& other) noexcept = default;

Grid::Planes::Planes(const Planes& other) : wire(other.wire) {
  other.MaterializeAll();
  values = other.values;
}

Grid::Planes& Grid::Planes::operator=(const Planes& other) {
  if (this != &other) {
    other.MaterializeAll();
    values = other.values;
    wire = other.wire;
    pending.reset();
  }
  return *this;
}

void Grid::Planes::MaterializeSlow(Channel c) const {
  const int i = static_cast<int>(c);
  if (!pending->waiting[i].load(std::memory_order_acquire)) return;
  std::lock_guard<std::mutex> lock(pending->mu);
  if (!pending->waiting[i].load(std::memory_order_relaxed)) return;
  const WirePlaneView view{wire->dtype[i], wire->view(i), wire->scale[i], wire->offset[i]};
  // DecodeOnFirstRead's precondition: the decoder checked this plane, so it cannot fail.
  const absl::Status decoded = DecodePlane(view, ChannelName(c), values[i]);
  if (!decoded.ok()) {
    std::fprintf(stderr, "Grid: pending plane %s failed to decode: %s\n",
                 std::string(ChannelName(c)).c_str(), std::string(decoded.message()).c_str());
    std::abort();
  }
  pending->waiting[i].store(false, std::memory_order_release);
}

void Grid::Planes::MaterializeAll() const {
  if (pending == nullptr) return;
  for (int c = 0; c < kNumChannels; ++c) MaterializeSlow(static_cast<Channel>(c));
}

void Grid::Planes::PrepareForWrite() {
  MaterializeAll();
  pending.reset();
  wire.reset();
}

void Grid::DecodeOnFirstRead(Channel c) {
  if (planes_.pending == nullptr) planes_.pending = std::make_unique<Pending>();
  planes_.pending->waiting[static_cast<int>(c)].store(true, std::memory_order_release);
}

float Grid::value(Channel c, std::size_t cell) const {
  const int i = static_cast<int>(c);
  if (planes_.pending != nullptr && planes_.pending->waiting[i].load(std::memory_order_acquire)) {
    const WirePlanes& wire = *planes_.wire;
    return DecodeCell({wire.dtype[i], wire.view(i), wire.scale[i], wire.offset[i]}, cell);
  }
  return planes_.values[i][cell];
}

bool Grid::is_pending(Channel c) const {
  return planes_.pending != nullptr &&
         planes_.pending->waiting[static_cast<int>(c)].load(std::memory_order_acquire);
}

LabelCounts CountLabels(std::span<const uint8_t> labels) {
  // Per block, 16-bit sums of (label & 1) = static and (label >> 1) = dynamic: at most one per
  // byte, so a block of 4096 cannot overflow, and the compiler vectorises the inner loop.
  constexpr std::size_t kBlock = 4096;
  LabelCounts counts;
  std::size_t i = 0;
  for (; i + kBlock <= labels.size(); i += kBlock) {
    uint16_t is_static = 0;
    uint16_t dynamic = 0;
    for (std::size_t k = i; k < i + kBlock; ++k) {
      is_static = static_cast<uint16_t>(is_static + (labels[k] & 1u));
      dynamic = static_cast<uint16_t>(dynamic + (labels[k] >> 1));
    }
    counts.is_static += is_static;
    counts.dynamic += dynamic;
  }
  for (; i < labels.size(); ++i) {
    counts.is_static += labels[i] == static_cast<uint8_t>(CellLabel::kStatic);
    counts.dynamic += labels[i] == static_cast<uint8_t>(CellLabel::kDynamic);
  }
  return counts;
}

}  // namespace dog
