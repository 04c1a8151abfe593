// The shared memory of one inference request: the planes its grid takes from registered regions
// (ResolveSharedPlane, for wire::GridFromProto) and the region its answer's cell data goes to
// (InferenceRequest.output_shared_memory: SharedMemoryOutput). Both hold the regions they use,
// so an Unregister during the frame does not unmap them under it.
#ifndef DOG_SERVER_SHARED_MEMORY_FRAME_H_
#define DOG_SERVER_SHARED_MEMORY_FRAME_H_

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "dog/v1/inference.pb.h"
#include "server/shared_memory_registry.h"
#include "wire/grid_codec.h"
#include "wire/response_codec.h"

namespace dog::server {

// The bytes a plane's reference names, with its region as their owner (a
// wire::SharedMemoryResolver). `registry` null: shared memory is off, every reference is
// refused (FAILED_PRECONDITION).
absl::StatusOr<wire::SharedPlaneBytes> ResolveSharedPlane(const SharedMemoryRegistry* registry,
                                                          const v1::SharedMemoryRef& ref,
                                                          uint64_t length, std::string_view field);

// Where an answer's labels and planes go in shared memory, one after the other from the
// request's offset: labels (rows * cols bytes), the probability plane (CNN tasks unless omitted)
// and the orientation plane (Orient with include_orientation_plane, FLOAT32).
struct SharedMemoryOutput {
  std::shared_ptr<const SharedRegion> region;  // null: the answer carries its own bytes
  std::string name;
  uint64_t labels_offset = 0;
  uint64_t probability_offset = 0;
  uint64_t orientation_offset = 0;
  uint64_t end = 0;
  wire::ProbabilityEncoding encoding;  // of the probability plane

  // Writes the cell data and points the response at it: labels_shared_memory set (labels stay
  // empty), the planes carry shared_memory. An empty `probability` (both spans) or `orientation`
  // is not written. Each span must have the size the layout reserved for it (rows * cols values).
  void Write(std::span<const uint8_t> labels, const wire::ProbabilityPlanes& probability,
             std::span<const float> orientation, v1::InferenceResponse* response) const;
};

// The output layout of `request` for `task` on its (validated) rows x cols grid, with the region
// held; a null region when the request names none. `registry` null: shared memory is off
// (FAILED_PRECONDITION for a request that names a region). NOT_FOUND for an unknown region,
// INVALID_ARGUMENT naming "output_shared_memory.offset" when the answer would not fit.
absl::StatusOr<SharedMemoryOutput> PrepareSharedMemoryOutput(const SharedMemoryRegistry* registry,
                                                             v1::Task task,
                                                             const v1::InferenceRequest& request);

}  // namespace dog::server

#endif  // DOG_SERVER_SHARED_MEMORY_FRAME_H_
