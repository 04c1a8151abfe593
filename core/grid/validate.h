// Validation of a decoded grid against the DOG invariants (DESIGN §4, §7). Every error is
// INVALID_ARGUMENT and names the field, the first offending cell (row, col), the value found and
// the value expected.
#ifndef DOG_CORE_GRID_VALIDATE_H_
#define DOG_CORE_GRID_VALIDATE_H_

#include <array>
#include <optional>
#include <string_view>

#include "absl/status/status.h"
#include "core/grid/grid.h"
#include "core/grid/plane_codec.h"

namespace dog {

struct ValidationOptions {
  // Tolerance on the mass constraints: m in [-tol, 1 + tol] and m(O) + m(F) <= 1 + tol. Masses
  // decoded from FLOAT16/UINT8 carry rounding error, hence the default.
  float mass_tolerance = 1e-3f;
  // Variances may be negative by at most this much ((m/s)^2; rounding of the producer).
  float variance_tolerance = 1e-6f;
};

// Checks: every value finite (no NaN/Inf in any channel); m(O), m(F) in [0, 1]; m(O) + m(F) <= 1;
// var_vx, var_vy >= 0 (within tolerances). `field_prefix` prefixes field names in messages
// (e.g. "grid." -> "grid.occ_mass").
absl::Status ValidateGrid(const Grid& grid, const ValidationOptions& options = {},
                          std::string_view field_prefix = "grid.");

// Per channel, an interval that every value of the channel is known to lie in (e.g.
// Uint8DecodedBounds of the wire plane it was decoded from), or nullopt. Same result as the
// overload above, provided the intervals hold: a range check that a channel's interval already
// satisfies is not repeated cell by cell (the m(O) + m(F) check always is).
using KnownBounds = std::array<std::optional<ValueBounds>, kNumChannels>;
// Whether ValidateGrid checks m(O) + m(F) <= 1, or the caller already has (CheckUint8MassSum).
enum class MassSum { kCheck, kChecked };
absl::Status ValidateGrid(const Grid& grid, const ValidationOptions& options,
                          std::string_view field_prefix, const KnownBounds& known,
                          MassSum mass_sum = MassSum::kCheck);

// ValidateGrid's m(O) + m(F) <= 1 check, on two UINT8 wire planes of a grid with `cols` columns,
// with the values DecodePlane gives them (bit for bit) and the same error, without decoding the
// planes. Precondition: both planes passed DecodePlane's checks (size, scale > 0, finite offset).
absl::Status CheckUint8MassSum(const WirePlaneView& occ, const WirePlaneView& free_mass, int cols,
                               const ValidationOptions& options, std::string_view field_prefix);

}  // namespace dog

#endif  // DOG_CORE_GRID_VALIDATE_H_
