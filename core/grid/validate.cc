#include "core/grid/validate.h"

#include <algorithm>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <optional>
#include <span>
#include <string>

#include "absl/strings/str_cat.h"

namespace dog {
namespace {

// Index of the first cell for which bad(i) holds, or nullopt. Scans in blocks with a branch-free
// OR-reduction (vectorised by the compiler), and only searches a block once it is known to
// contain an offender, so valid grids cost one streaming pass.
template <typename Bad>
std::optional<std::size_t> FirstBad(std::size_t n, Bad bad) {
  constexpr std::size_t kBlock = 2048;
  for (std::size_t start = 0; start < n; start += kBlock) {
    const std::size_t end = std::min(n, start + kBlock);
    bool any = false;
    for (std::size_t i = start; i < end; ++i) any |= bad(i);
    if (!any) continue;
    for (std::size_t i = start; i < end; ++i) {
      if (bad(i)) return i;
    }
  }
  return std::nullopt;
}

// Shortest representation that reads back as the same float ("1.0000001", "nan", "-inf").
std::string FormatValue(float value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

std::string CellName(const Grid& grid, std::size_t index) {
  const auto cols = static_cast<std::size_t>(grid.cols());
  return absl::StrCat("cell (row ", index / cols, ", col ", index % cols, ")");
}

std::string FieldName(std::string_view prefix, Channel channel) {
  return absl::StrCat(prefix, ChannelName(channel));
}

bool NotFinite(float v) { return !(std::fabs(v) <= FLT_MAX); }  // NaN compares false

}  // namespace

absl::Status ValidateGrid(const Grid& grid, const ValidationOptions& options,
                          std::string_view field_prefix) {
  const std::size_t n = grid.cell_count();

  for (int c = 0; c < kNumChannels; ++c) {
    const Channel channel = static_cast<Channel>(c);
    const std::span<const float> plane = grid.plane(channel);
    if (auto i = FirstBad(n, [&](std::size_t k) { return NotFinite(plane[k]); })) {
      return absl::InvalidArgumentError(absl::StrCat(FieldName(field_prefix, channel), ": ",
                                                     CellName(grid, *i), " is ",
                                                     FormatValue(plane[*i]),
                                                     "; expected a finite value"));
    }
  }

  const float mass_lo = -options.mass_tolerance;
  const float mass_hi = 1.0f + options.mass_tolerance;
  for (Channel channel : {Channel::kOccMass, Channel::kFreeMass}) {
    const std::span<const float> plane = grid.plane(channel);
    auto out_of_range = [&](std::size_t k) { return plane[k] < mass_lo || plane[k] > mass_hi; };
    if (auto i = FirstBad(n, out_of_range)) {
      return absl::InvalidArgumentError(absl::StrCat(
          FieldName(field_prefix, channel), ": ", CellName(grid, *i), " is ",
          FormatValue(plane[*i]), "; expected a mass in [0, 1] (tolerance ",
          FormatValue(options.mass_tolerance), ")"));
    }
  }

  const std::span<const float> occ = grid.plane(Channel::kOccMass);
  const std::span<const float> free_mass = grid.plane(Channel::kFreeMass);
  if (auto i = FirstBad(n, [&](std::size_t k) { return occ[k] + free_mass[k] > mass_hi; })) {
    return absl::InvalidArgumentError(absl::StrCat(
        FieldName(field_prefix, Channel::kOccMass), " + ",
        FieldName(field_prefix, Channel::kFreeMass), ": ", CellName(grid, *i), " sums to ",
        FormatValue(occ[*i] + free_mass[*i]), " (", FormatValue(occ[*i]), " + ",
        FormatValue(free_mass[*i]), "); expected m(O) + m(F) <= 1 (tolerance ",
        FormatValue(options.mass_tolerance), ")"));
  }

  const float var_lo = -options.variance_tolerance;
  for (Channel channel : {Channel::kVarVx, Channel::kVarVy}) {
    const std::span<const float> plane = grid.plane(channel);
    if (auto i = FirstBad(n, [&](std::size_t k) { return plane[k] < var_lo; })) {
      return absl::InvalidArgumentError(absl::StrCat(
          FieldName(field_prefix, channel), ": ", CellName(grid, *i), " is ",
          FormatValue(plane[*i]), "; expected a variance >= 0 (m/s)^2 (tolerance ",
          FormatValue(options.variance_tolerance), ")"));
    }
  }
  return absl::OkStatus();
}

}  // namespace dog
