#include "core/grid/grid.h"

#include <cmath>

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
  for (auto& plane : planes_) {
    if (zero) {
      plane.assign(geometry_.cell_count(), 0.0f);
    } else {
      plane.resize(geometry_.cell_count());
    }
  }
}

}  // namespace dog
