#include "wire/grid_codec.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/grid/grid.h"
#include "core/grid/plane_codec.h"
#include "core/grid/validate.h"

namespace dog::wire {
namespace {

// The wire plane of `channel`, or nullptr when the message does not carry it.
const v1::Plane* PlaneOf(const v1::DogGrid& msg, Channel channel) {
  switch (channel) {
    case Channel::kOccMass:
      return msg.has_occ_mass() ? &msg.occ_mass() : nullptr;
    case Channel::kFreeMass:
      return msg.has_free_mass() ? &msg.free_mass() : nullptr;
    case Channel::kVelX:
      return msg.has_vel_x() ? &msg.vel_x() : nullptr;
    case Channel::kVelY:
      return msg.has_vel_y() ? &msg.vel_y() : nullptr;
    case Channel::kVarVx:
      return msg.has_var_vx() ? &msg.var_vx() : nullptr;
    case Channel::kVarVy:
      return msg.has_var_vy() ? &msg.var_vy() : nullptr;
    case Channel::kCovVxy:
      return msg.has_cov_vxy() ? &msg.cov_vxy() : nullptr;
  }
  return nullptr;
}

v1::Plane* MutablePlaneOf(v1::DogGrid* msg, Channel channel) {
  switch (channel) {
    case Channel::kOccMass:
      return msg->mutable_occ_mass();
    case Channel::kFreeMass:
      return msg->mutable_free_mass();
    case Channel::kVelX:
      return msg->mutable_vel_x();
    case Channel::kVelY:
      return msg->mutable_vel_y();
    case Channel::kVarVx:
      return msg->mutable_var_vx();
    case Channel::kVarVy:
      return msg->mutable_var_vy();
    case Channel::kCovVxy:
      return msg->mutable_cov_vxy();
  }
  return nullptr;
}

bool IsKnownDtype(int dtype) {
  return dtype == static_cast<int>(PlaneDtype::kFloat32) ||
         dtype == static_cast<int>(PlaneDtype::kFloat16) ||
         dtype == static_cast<int>(PlaneDtype::kUint8);
}

absl::Status CheckDimension(uint32_t value, const char* field) {
  if (value < 1 || value > static_cast<uint32_t>(kMaxGridDim)) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": expected 1..", kMaxGridDim, ", got ", value));
  }
  return absl::OkStatus();
}

// A plane's bytes and, for a plane in shared memory, what keeps them mapped.
struct CheckedPlane {
  WirePlaneView view;
  std::shared_ptr<const void> owner;
};

// Checks one plane's dtype, byte count and UINT8 map against the grid size, before any
// allocation, and returns a view of its bytes (from the message, or from shared memory through
// `resolver`). `field` is e.g. "grid.vel_x".
absl::StatusOr<CheckedPlane> CheckedView(const v1::Plane* plane, const std::string& field,
                                         uint32_t rows, uint32_t cols,
                                         const SharedMemoryResolver* resolver) {
  if (plane == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat(field, ": required plane is missing"));
  }
  const int dtype = static_cast<int>(plane->dtype());
  if (!IsKnownDtype(dtype)) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ".dtype: expected FLOAT32 (1), FLOAT16 (2) or UINT8 (3), got ", dtype,
                     dtype == 0 ? " (UNSPECIFIED)" : " (unknown)"));
  }
  const auto pdtype = static_cast<PlaneDtype>(dtype);
  const uint64_t expected = static_cast<uint64_t>(rows) * cols * DtypeSize(pdtype);
  CheckedPlane checked{ViewOf(*plane), nullptr};
  WirePlaneView& view = checked.view;
  if (plane->has_shared_memory()) {
    if (!plane->data().empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ": expected data or shared_memory, not both (data has ",
                       plane->data().size(), " bytes)"));
    }
    const std::string ref_field = absl::StrCat(field, ".shared_memory");
    if (resolver == nullptr) {
      return absl::FailedPreconditionError(
          absl::StrCat(ref_field, ": shared-memory planes are not accepted here"));
    }
    absl::StatusOr<SharedPlaneBytes> bytes =
        (*resolver)(plane->shared_memory(), expected, ref_field);
    if (!bytes.ok()) return bytes.status();
    view.data = bytes->bytes;
    checked.owner = std::move(bytes->owner);
  }
  if (view.data.size() != expected) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ".data: expected ", expected, " bytes (", rows, " x ", cols, " ",
                     std::string(DtypeName(pdtype)), "), got ", view.data.size()));
  }
  if (pdtype == PlaneDtype::kUint8) {
    if (!std::isfinite(plane->scale()) || plane->scale() <= 0.0f) {
      return absl::InvalidArgumentError(absl::StrCat(
          field, ".scale: expected a finite value > 0 for UINT8, got ", plane->scale()));
    }
    if (!std::isfinite(plane->offset())) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ".offset: expected a finite value for UINT8, got ", plane->offset()));
    }
  }
  return checked;
}

// [lo, hi] of the finite values (masses: always [0, 1]); a degenerate range is widened by 1.
AffineMap RangeOf(std::span<const float> values, bool is_mass) {
  if (is_mass) return Uint8RangeFor(0.0f, 1.0f);
  float lo = 0.0f;
  float hi = 0.0f;
  bool any = false;
  for (float v : values) {
    if (!std::isfinite(v)) continue;
    lo = any ? std::min(lo, v) : v;
    hi = any ? std::max(hi, v) : v;
    any = true;
  }
  if (!(hi > lo)) hi = lo + 1.0f;
  return Uint8RangeFor(lo, hi);
}

}  // namespace

absl::StatusOr<Grid> GridFromProto(const v1::DogGrid& msg, const ValidationOptions& validation) {
  return GridFromProto(msg, validation, KeepWirePlanes::kNo);
}

absl::StatusOr<Grid> GridFromProto(const v1::DogGrid& msg, const ValidationOptions& validation,
                                   KeepWirePlanes keep) {
  return GridFromProto(msg, validation, keep, nullptr);
}

absl::StatusOr<Grid> GridFromProto(const v1::DogGrid& msg, const ValidationOptions& validation,
                                   KeepWirePlanes keep, const SharedMemoryResolver* resolver) {
  if (absl::Status s = CheckDimension(msg.rows(), "grid.rows"); !s.ok()) return s;
  if (absl::Status s = CheckDimension(msg.cols(), "grid.cols"); !s.ok()) return s;
  if (static_cast<uint64_t>(msg.rows()) * msg.cols() > kMaxCells) {
    return absl::InvalidArgumentError(
        absl::StrCat("grid: rows x cols must be at most ", kMaxCells, " cells"));
  }
  if (!std::isfinite(msg.cell_size_m()) || msg.cell_size_m() <= 0.0f) {
    return absl::InvalidArgumentError(
        absl::StrCat("grid.cell_size_m: expected a finite value > 0, got ", msg.cell_size_m()));
  }
  if (!std::isfinite(msg.origin().x_m()) || !std::isfinite(msg.origin().y_m())) {
    return absl::InvalidArgumentError("grid.origin: expected finite coordinates");
  }
  std::array<WirePlaneView, kNumChannels> views;
  std::array<std::shared_ptr<const void>, kNumChannels> owners;  // of shared-memory planes
  for (int c = 0; c < kNumChannels; ++c) {
    const auto channel = static_cast<Channel>(c);
    const std::string field = absl::StrCat("grid.", std::string(ChannelName(channel)));
    absl::StatusOr<CheckedPlane> checked =
        CheckedView(PlaneOf(msg, channel), field, msg.rows(), msg.cols(), resolver);
    if (!checked.ok()) return checked.status();
    views[c] = checked->view;
    owners[c] = std::move(checked->owner);
  }

  GridGeometry geometry;
  geometry.rows = static_cast<int>(msg.rows());
  geometry.cols = static_cast<int>(msg.cols());
  geometry.cell_size_m = msg.cell_size_m();
  geometry.origin_x_m = msg.origin().x_m();
  geometry.origin_y_m = msg.origin().y_m();
  // CheckedView checked each plane's presence, size and UINT8 map, so decoding cannot fail below.
  absl::StatusOr<Grid> grid = Grid::CreateForOverwrite(geometry);
  if (!grid.ok()) return grid.status();
  grid->timestamp_us = msg.timestamp_us();
  grid->frame_index = msg.frame_index();
  grid->source_id = msg.source_id();
  grid->ego.x_m = msg.ego_pose().x_m();
  grid->ego.y_m = msg.ego_pose().y_m();
  grid->ego.yaw_rad = msg.ego_pose().yaw_rad();

  // With kYes, the UINT8 planes are decoded only when the host first reads them: the backend
  // uploads their bytes, and a Segment frame's host work reads only the velocities of the
  // object cells (Grid::value). The other planes are decoded now.
  const auto lazy = [&](int c) {
    return keep == KeepWirePlanes::kYes && views[c].dtype == PlaneDtype::kUint8;
  };
  // The bytes the backend will upload. A UINT8 plane in shared memory is read in place (kept
  // mapped by its owner); every other plane is copied first and then decoded from the copy, so
  // that the bytes uploaded are the bytes validated, whatever a client does to its region.
  std::shared_ptr<WirePlanes> wire;
  if (keep == KeepWirePlanes::kYes) {
    for (int c = 0; c < kNumChannels; ++c) {
      if (views[c].dtype == PlaneDtype::kFloat32) continue;
      if (wire == nullptr) wire = std::make_shared<WirePlanes>();
      if (views[c].dtype == PlaneDtype::kUint8 && owners[c] != nullptr) {
        wire->shared[c] = views[c].data;
        if (std::find(wire->keep_alive.begin(), wire->keep_alive.end(), owners[c]) ==
            wire->keep_alive.end()) {
          wire->keep_alive.push_back(owners[c]);
        }
      } else {
        wire->bytes[c] = std::string(views[c].data);
        views[c].data = wire->bytes[c];
      }
    }
  }
  // A UINT8 plane's values lie within its map's range, which validation then need not rescan.
  KnownBounds known;
  for (int c = 0; c < kNumChannels; ++c) {
    const auto channel = static_cast<Channel>(c);
    if (views[c].dtype == PlaneDtype::kUint8) {
      known[c] = Uint8DecodedBounds(views[c].scale, views[c].offset);
    }
    if (lazy(c)) continue;
    const std::string field = absl::StrCat("grid.", std::string(ChannelName(channel)));
    if (absl::Status s = DecodePlane(views[c], field, grid->plane(channel)); !s.ok()) return s;
  }
  if (wire != nullptr) {
    for (int c = 0; c < kNumChannels; ++c) {
      wire->dtype[c] = views[c].dtype;
      wire->scale[c] = views[c].scale;
      wire->offset[c] = views[c].offset;
    }
    grid->set_wire_planes(std::move(wire));
    // After every eager plane is written: a mutable plane() would decode pending planes.
    for (int c = 0; c < kNumChannels; ++c) {
      if (lazy(c)) grid->DecodeOnFirstRead(static_cast<Channel>(c));
    }
  }
  // Two pending UINT8 masses: their sum is checked on the bytes, after every other check passed
  // (so errors keep ValidateGrid's order), and validation decodes neither. A grid that fails is
  // checked in full, which decodes pending planes to name the first error.
  constexpr int kOcc = static_cast<int>(Channel::kOccMass);
  constexpr int kFree = static_cast<int>(Channel::kFreeMass);
  const bool masses_on_bytes = lazy(kOcc) && lazy(kFree);
  if (absl::Status s = ValidateGrid(*grid, validation, "grid.", known,
                                    masses_on_bytes ? MassSum::kChecked : MassSum::kCheck);
      !s.ok()) {
    return s;
  }
  if (masses_on_bytes) {
    if (absl::Status s =
            CheckUint8MassSum(views[kOcc], views[kFree], geometry.cols, validation, "grid.");
        !s.ok()) {
      return s;
    }
  }
  return grid;
}

v1::DogGrid GridToProto(const Grid& grid, PlaneDtype dtype) {
  v1::DogGrid msg;
  msg.set_rows(static_cast<uint32_t>(grid.rows()));
  msg.set_cols(static_cast<uint32_t>(grid.cols()));
  msg.set_cell_size_m(grid.geometry().cell_size_m);
  msg.set_timestamp_us(grid.timestamp_us);
  msg.set_frame_index(grid.frame_index);
  msg.set_source_id(grid.source_id);
  msg.mutable_ego_pose()->set_x_m(grid.ego.x_m);
  msg.mutable_ego_pose()->set_y_m(grid.ego.y_m);
  msg.mutable_ego_pose()->set_yaw_rad(grid.ego.yaw_rad);
  msg.mutable_origin()->set_x_m(grid.geometry().origin_x_m);
  msg.mutable_origin()->set_y_m(grid.geometry().origin_y_m);
  for (int c = 0; c < kNumChannels; ++c) {
    const auto channel = static_cast<Channel>(c);
    v1::Plane* out = MutablePlaneOf(&msg, channel);
    if (dtype == PlaneDtype::kUint8) {
      const bool is_mass = channel == Channel::kOccMass || channel == Channel::kFreeMass;
      const AffineMap map = RangeOf(grid.plane(channel), is_mass);
      out->set_dtype(v1::PLANE_DTYPE_UINT8);
      out->set_scale(map.scale);
      out->set_offset(map.offset);
      out->set_data(EncodePlane(grid.plane(channel), dtype, map.scale, map.offset));
    } else {
      SetPlane(grid.plane(channel), dtype, out);
    }
  }
  return msg;
}

WirePlaneView ViewOf(const v1::Plane& plane) {
  WirePlaneView view;
  view.dtype = static_cast<PlaneDtype>(static_cast<int>(plane.dtype()));
  view.data = plane.data();
  view.scale = plane.scale();
  view.offset = plane.offset();
  return view;
}

void SetPlane(std::span<const float> values, PlaneDtype dtype, v1::Plane* out) {
  out->Clear();
  if (dtype == PlaneDtype::kUnspecified) dtype = PlaneDtype::kFloat32;
  out->set_dtype(static_cast<v1::PlaneDtype>(static_cast<int>(dtype)));
  if (dtype == PlaneDtype::kUint8) {
    const AffineMap map = RangeOf(values, /*is_mass=*/false);
    out->set_scale(map.scale);
    out->set_offset(map.offset);
    out->set_data(EncodePlane(values, dtype, map.scale, map.offset));
  } else {
    out->set_data(EncodePlane(values, dtype));
  }
}

}  // namespace dog::wire
