// Conversion between the wire messages (dog.v1) and the core types. The only place where
// protobuf meets core; used by server/, client/ and sim/.
#ifndef DOG_WIRE_GRID_CODEC_H_
#define DOG_WIRE_GRID_CODEC_H_

#include <cstdint>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "absl/functional/function_ref.h"
#include "absl/status/statusor.h"
#include "core/grid/grid.h"
#include "core/grid/plane_codec.h"
#include "core/grid/validate.h"
#include "dog/v1/grid.pb.h"

namespace dog::wire {

// Largest rows * cols accepted before any allocation (4096 x 4096).
inline constexpr uint64_t kMaxCells = 4096ull * 4096ull;

// Decodes and validates a wire grid. INVALID_ARGUMENT naming the field ("grid.rows",
// "grid.vel_x.data", ...) and the expected value for: rows/cols outside 1..4096, cell_size_m not
// finite and > 0, a missing plane, wrong byte counts, bad UINT8 scale/offset, and every
// ValidateGrid violation. Sizes are checked before anything is allocated.
absl::StatusOr<Grid> GridFromProto(const v1::DogGrid& msg,
                                   const ValidationOptions& validation = {});

// What GridFromProto keeps besides the decoded planes.
enum class KeepWirePlanes : bool {
  kNo = false,
  // Attach a copy of the UINT8 and FLOAT16 plane bytes (Grid::wire_planes) when at least one
  // plane has such a dtype, for a backend that uploads them (ModelInfo::uploads_wire_planes).
  kYes = true,
};
absl::StatusOr<Grid> GridFromProto(const v1::DogGrid& msg, const ValidationOptions& validation,
                                   KeepWirePlanes keep);

// The bytes a plane's shared_memory reference names: valid while `owner` is held (null: only
// until the decode returns).
struct SharedPlaneBytes {
  std::string_view bytes;
  std::shared_ptr<const void> owner;
};
// The `length` bytes a plane's shared_memory reference names, or an error naming `field` (e.g.
// "grid.vel_x.shared_memory"): NOT_FOUND for an unknown region, INVALID_ARGUMENT for bytes
// outside it. Called only for planes that carry a reference.
using SharedMemoryResolver = absl::FunctionRef<absl::StatusOr<SharedPlaneBytes>(
    const v1::SharedMemoryRef& ref, uint64_t length, std::string_view field)>;

// Same, for a grid whose planes may lie in shared memory: `resolver` finds their bytes, or is
// null, and then a plane with a reference is refused (FAILED_PRECONDITION). With kYes, a UINT8
// plane in shared memory whose owner is set is kept as a view of that memory (WirePlanes::shared,
// the owner held in keep_alive) instead of a copy; any byte is a valid UINT8 value, so bytes
// the client changes later cannot make the grid invalid. Every other plane is decoded or copied
// before this returns.
absl::StatusOr<Grid> GridFromProto(const v1::DogGrid& msg, const ValidationOptions& validation,
                                   KeepWirePlanes keep, const SharedMemoryResolver* resolver);

// Encodes a grid. Float planes use `dtype`; for UINT8 each plane gets the affine map that covers
// its [min, max] (masses always [0, 1]).
v1::DogGrid GridToProto(const Grid& grid, PlaneDtype dtype = PlaneDtype::kFloat32);

// Wire plane <-> floats, for single planes (labels use raw bytes instead).
WirePlaneView ViewOf(const v1::Plane& plane);
void SetPlane(std::span<const float> values, PlaneDtype dtype, v1::Plane* out);

}  // namespace dog::wire

#endif  // DOG_WIRE_GRID_CODEC_H_
