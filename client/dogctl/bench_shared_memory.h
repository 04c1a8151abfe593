// dogctl bench --shared-memory: one region registered with the server holds every frame's
// planes (placed once, before the sweep) and one answer slot per request outstanding. Each call
// takes a free slot for its answer (output_shared_memory) and gives it back once answered.
// Thread-safe.
#ifndef DOG_CLIENT_DOGCTL_BENCH_SHARED_MEMORY_H_
#define DOG_CLIENT_DOGCTL_BENCH_SHARED_MEMORY_H_

#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include "absl/status/statusor.h"
#include "client/dog_client.h"
#include "client/shared_memory_region.h"
#include "dog/v1/inference.pb.h"

namespace dog::dogctl {

class BenchSharedMemory {
 public:
  // Moves the planes of `requests` into a new region registered through `client`, with `slots`
  // answer slots (the most requests outstanding at once), each large enough for any answer of
  // the frames: labels, a FLOAT32 probability plane and a FLOAT32 orientation plane.
  static absl::StatusOr<std::unique_ptr<BenchSharedMemory>> Create(
      const client::DogClient& client, std::vector<v1::InferenceRequest>* requests, int slots);

  // A free answer slot; callers hold one of `slots` permits, so there always is one.
  int AcquireSlot();
  void ReleaseSlot(int slot);
  // The reference for output_shared_memory of `slot`.
  v1::SharedMemoryRef OutputRef(int slot) const;

  uint64_t plane_bytes() const { return plane_bytes_; }  // all frames' planes together
  uint64_t slot_bytes() const { return slot_bytes_; }
  const client::SharedMemoryRegion& region() const { return *region_; }

 private:
  std::unique_ptr<client::SharedMemoryRegion> region_;
  uint64_t plane_bytes_ = 0;
  uint64_t slot_bytes_ = 0;
  std::mutex mu_;
  std::vector<int> free_;
};

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_BENCH_SHARED_MEMORY_H_
