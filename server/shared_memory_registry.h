// Shared-memory regions that clients on this host registered (DogInference.RegisterSharedMemory),
// by name, and the slices of them that requests name (dog.v1.SharedMemoryRef). Thread-safe. A
// region stays mapped for as long as anything holds it: a frame that resolved it keeps using it
// after Unregister, and the mapping goes when the last holder lets go.
#ifndef DOG_SERVER_SHARED_MEMORY_REGISTRY_H_
#define DOG_SERVER_SHARED_MEMORY_REGISTRY_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/engine/backend.h"
#include "core/io/shared_memory.h"
#include "dog/v1/grid.pb.h"
#include "dog/v1/inference.pb.h"

namespace dog::server {

using SharedRegion = io::SharedMemoryFile;

class SharedMemoryRegistry {
 public:
  struct Limits {
    std::size_t max_regions = 256;
    uint64_t max_bytes = uint64_t{64} << 30;  // all regions together
    // Regions are page-locked (Pinner) while these bytes are not exceeded; the ones beyond are
    // registered unpinned, so that clients cannot lock most of the host's RAM.
    uint64_t max_pinned_bytes = uint64_t{4} << 30;
  };
  // Page-locks a newly mapped region for the devices (engine::Backend::PinHostMemory), so that
  // planes in it are uploaded without a staging copy; the handle lives as long as the mapping
  // and goes before it. Returning null (or an error) pins nothing: the region serves as well,
  // with one more copy per plane. Called outside the registry's lock; must be thread-safe.
  using Pinner = std::function<absl::StatusOr<std::unique_ptr<engine::HostMemoryPin>>(
      std::span<std::byte> bytes)>;

  SharedMemoryRegistry() = default;
  explicit SharedMemoryRegistry(Limits limits, Pinner pinner = nullptr)
      : limits_(limits), pinner_(std::move(pinner)) {}

  // Maps the client's memfd (io::SharedMemoryFile::Open) under request.name. INVALID_ARGUMENT
  // for a bad name or size, ALREADY_EXISTS for a name in use, RESOURCE_EXHAUSTED beyond the
  // limits, and Open's errors for the file.
  absl::Status Register(const v1::RegisterSharedMemoryRequest& request);
  // NOT_FOUND when no region has the name.
  absl::Status Unregister(std::string_view name);

  // The region `name`, held by the caller; NOT_FOUND naming `field` (e.g.
  // "grid.vel_x.shared_memory.region") when none is registered under it.
  absl::StatusOr<std::shared_ptr<const SharedRegion>> Find(std::string_view name,
                                                           std::string_view field) const;

  std::size_t size() const;
  uint64_t total_bytes() const;
  // Regions registered now whose pinning succeeded.
  std::size_t pinned() const;

 private:
  // A region and its pin: members go in reverse order, the pin before the mapping.
  struct PinnedRegion {
    SharedRegion file;
    std::unique_ptr<engine::HostMemoryPin> pin;
  };

  Limits limits_;
  Pinner pinner_;
  mutable std::mutex mu_;
  struct Entry {
    std::shared_ptr<const SharedRegion> region;  // aliases a PinnedRegion
    bool pinned = false;
  };
  std::map<std::string, Entry, std::less<>> regions_;
  uint64_t total_bytes_ = 0;   // registered and being registered
  uint64_t pinned_bytes_ = 0;  // of pinned registered regions and pins being made
};

// The `length` bytes of `region` at `offset`; INVALID_ARGUMENT naming `field` + ".offset" when
// they do not lie within it.
absl::StatusOr<std::span<std::byte>> SliceOf(const SharedRegion& region, std::string_view name,
                                             uint64_t offset, uint64_t length,
                                             std::string_view field);

}  // namespace dog::server

#endif  // DOG_SERVER_SHARED_MEMORY_REGISTRY_H_
