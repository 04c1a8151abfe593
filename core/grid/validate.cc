#include "core/grid/validate.h"

#include <algorithm>
#include <array>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "absl/strings/str_cat.h"
#include "core/grid/vector_clones.h"

namespace dog {
namespace {

// Debian's abseil is built with its own absl::string_view (not std::string_view).
absl::string_view Sv(std::string_view s) { return absl::string_view(s.data(), s.size()); }

// Index of the first value outside [lo, hi] (NaN counts as outside), or nullopt. A branch-free
// OR-reduction (which the compiler vectorises) decides whether there is one at all, so a valid
// plane costs one streaming pass; only a failing plane is searched a second time.
DOG_VECTOR_CLONES std::optional<std::size_t> FirstOutside(std::span<const float> plane, float lo,
                                                          float hi) {
  const float* p = plane.data();
  const std::size_t n = plane.size();
  int bad = 0;
  for (std::size_t i = 0; i < n; ++i) {
    bad |= static_cast<int>(!(p[i] >= lo)) | static_cast<int>(!(p[i] <= hi));
  }
  if (bad == 0) return std::nullopt;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(p[i] >= lo) || !(p[i] <= hi)) return i;
  }
  return std::nullopt;
}

// Index of the first cell with a[i] + b[i] > hi (float sum), or nullopt. Same scheme.
DOG_VECTOR_CLONES std::optional<std::size_t> FirstSumAbove(std::span<const float> a,
                                                           std::span<const float> b, float hi) {
  const float* pa = a.data();
  const float* pb = b.data();
  const std::size_t n = a.size();
  int bad = 0;
  for (std::size_t i = 0; i < n; ++i) bad |= static_cast<int>(pa[i] + pb[i] > hi);
  if (bad == 0) return std::nullopt;
  for (std::size_t i = 0; i < n; ++i) {
    if (pa[i] + pb[i] > hi) return i;
  }
  return std::nullopt;
}

// Shortest representation that reads back as the same float ("1.0000001", "nan", "-inf").
std::string FormatValue(float value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

std::string CellName(int cols, std::size_t index) {
  const auto n = static_cast<std::size_t>(cols);
  return absl::StrCat("cell (row ", index / n, ", col ", index % n, ")");
}

std::string CellName(const Grid& grid, std::size_t index) { return CellName(grid.cols(), index); }

std::string FieldName(std::string_view prefix, Channel channel) {
  return absl::StrCat(Sv(prefix), Sv(ChannelName(channel)));
}

// The interval a channel's values must lie in: finite everywhere, masses within tolerance of
// [0, 1], variances not below -tolerance.
ValueBounds AllowedBounds(Channel channel, const ValidationOptions& options) {
  switch (channel) {
    case Channel::kOccMass:
    case Channel::kFreeMass:
      return ValueBounds{.lo = -options.mass_tolerance, .hi = 1.0f + options.mass_tolerance};
    case Channel::kVarVx:
    case Channel::kVarVy:
      return ValueBounds{.lo = -options.variance_tolerance, .hi = FLT_MAX};
    default:
      return ValueBounds{.lo = -FLT_MAX, .hi = FLT_MAX};
  }
}

// Whether every channel lies in its allowed interval: one pass per channel (none where `known`
// proves it), instead of the separate finiteness and range passes that name the error.
bool AllChannelsInside(const Grid& grid, const ValidationOptions& options,
                       const KnownBounds& known) {
  for (int c = 0; c < kNumChannels; ++c) {
    const Channel channel = static_cast<Channel>(c);
    const ValueBounds allowed = AllowedBounds(channel, options);
    if (known[c] && known[c]->lo >= allowed.lo && known[c]->hi <= allowed.hi) continue;
    if (FirstOutside(grid.plane(channel), allowed.lo, allowed.hi)) return false;
  }
  return true;
}

absl::Status MassSumError(std::string_view field_prefix, std::size_t cell, int cols, float occ,
                          float free_mass, const ValidationOptions& options) {
  return absl::InvalidArgumentError(absl::StrCat(
      FieldName(field_prefix, Channel::kOccMass), " + ",
      FieldName(field_prefix, Channel::kFreeMass), ": ", CellName(cols, cell), " sums to ",
      FormatValue(occ + free_mass), " (", FormatValue(occ), " + ", FormatValue(free_mass),
      "); expected m(O) + m(F) <= 1 (tolerance ", FormatValue(options.mass_tolerance), ")"));
}

absl::Status CheckMassSum(const Grid& grid, const ValidationOptions& options,
                          std::string_view field_prefix) {
  const std::span<const float> occ = grid.plane(Channel::kOccMass);
  const std::span<const float> free_mass = grid.plane(Channel::kFreeMass);
  if (auto i = FirstSumAbove(occ, free_mass, 1.0f + options.mass_tolerance)) {
    return MassSumError(field_prefix, *i, grid.cols(), occ[*i], free_mass[*i], options);
  }
  return absl::OkStatus();
}

// Every check in the documented order (finiteness of all channels first), naming the first
// offending cell. Only run on grids that fail AllChannelsInside.
absl::Status NameTheError(const Grid& grid, const ValidationOptions& options,
                          std::string_view field_prefix) {
  for (int c = 0; c < kNumChannels; ++c) {
    const Channel channel = static_cast<Channel>(c);
    const std::span<const float> plane = grid.plane(channel);
    if (auto i = FirstOutside(plane, -FLT_MAX, FLT_MAX)) {
      return absl::InvalidArgumentError(
          absl::StrCat(FieldName(field_prefix, channel), ": ", CellName(grid, *i), " is ",
                       FormatValue(plane[*i]), "; expected a finite value"));
    }
  }

  for (Channel channel : {Channel::kOccMass, Channel::kFreeMass}) {
    const std::span<const float> plane = grid.plane(channel);
    const ValueBounds mass = AllowedBounds(channel, options);
    if (auto i = FirstOutside(plane, mass.lo, mass.hi)) {
      return absl::InvalidArgumentError(
          absl::StrCat(FieldName(field_prefix, channel), ": ", CellName(grid, *i), " is ",
                       FormatValue(plane[*i]), "; expected a mass in [0, 1] (tolerance ",
                       FormatValue(options.mass_tolerance), ")"));
    }
  }

  if (absl::Status s = CheckMassSum(grid, options, field_prefix); !s.ok()) return s;

  for (Channel channel : {Channel::kVarVx, Channel::kVarVy}) {
    const std::span<const float> plane = grid.plane(channel);
    const ValueBounds variance = AllowedBounds(channel, options);
    if (auto i = FirstOutside(plane, variance.lo, variance.hi)) {
      return absl::InvalidArgumentError(
          absl::StrCat(FieldName(field_prefix, channel), ": ", CellName(grid, *i), " is ",
                       FormatValue(plane[*i]), "; expected a variance >= 0 (m/s)^2 (tolerance ",
                       FormatValue(options.variance_tolerance), ")"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ValidateGrid(const Grid& grid, const ValidationOptions& options,
                          std::string_view field_prefix) {
  return ValidateGrid(grid, options, field_prefix, KnownBounds{});
}

absl::Status ValidateGrid(const Grid& grid, const ValidationOptions& options,
                          std::string_view field_prefix, const KnownBounds& known,
                          MassSum mass_sum) {
  if (!AllChannelsInside(grid, options, known)) return NameTheError(grid, options, field_prefix);
  if (mass_sum == MassSum::kChecked) return absl::OkStatus();
  return CheckMassSum(grid, options, field_prefix);
}

absl::Status CheckUint8MassSum(const WirePlaneView& occ, const WirePlaneView& free_mass, int cols,
                               const ValidationOptions& options, std::string_view field_prefix) {
  const float hi = 1.0f + options.mass_tolerance;
  // The sums as ValidateGrid would form them from the decoded planes, in one vectorised pass;
  // only a grid that fails looks for the first bad cell below.
  if (!AnyUint8SumAbove(occ, free_mass, hi)) return absl::OkStatus();
  const std::array<float, 256> occ_values = Uint8ByteValues(occ);
  const std::array<float, 256> free_values = Uint8ByteValues(free_mass);
  const auto* o = reinterpret_cast<const unsigned char*>(occ.data.data());
  const auto* f = reinterpret_cast<const unsigned char*>(free_mass.data.data());
  const std::size_t n = occ.data.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (occ_values[o[i]] + free_values[f[i]] > hi) {
      return MassSumError(field_prefix, i, cols, occ_values[o[i]], free_values[f[i]], options);
    }
  }
  return absl::OkStatus();
}

}  // namespace dog
