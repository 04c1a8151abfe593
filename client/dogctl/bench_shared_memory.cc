#include "client/dogctl/bench_shared_memory.h"

#include <unistd.h>

#include <algorithm>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace dog::dogctl {

absl::StatusOr<std::unique_ptr<BenchSharedMemory>> BenchSharedMemory::Create(
    const client::DogClient& client, std::vector<v1::InferenceRequest>* requests, int slots) {
  if (slots < 1) return absl::InvalidArgumentError("shared memory: at least one answer slot");
  auto shm = std::make_unique<BenchSharedMemory>();
  uint64_t max_cells = 0;
  uint64_t plane_bytes = 0;
  for (const v1::InferenceRequest& r : *requests) {
    plane_bytes += r.grid().ByteSizeLong();  // at least the planes' bytes
    max_cells = std::max<uint64_t>(max_cells, uint64_t{r.grid().rows()} * r.grid().cols());
  }
  // Labels (1 byte), probability and orientation (up to 4 bytes each) per cell.
  shm->slot_bytes_ = max_cells * 9;
  const uint64_t size = plane_bytes + shm->slot_bytes_ * static_cast<uint64_t>(slots);
  // One name per process, so that two benches against one server do not collide.
  absl::StatusOr<std::unique_ptr<client::SharedMemoryRegion>> region =
      client::SharedMemoryRegion::Create(client, absl::StrCat("dogctl-bench-", getpid()), size);
  if (!region.ok()) return region.status();
  shm->region_ = *std::move(region);
  uint64_t at = 0;
  for (v1::InferenceRequest& r : *requests) {
    absl::StatusOr<uint64_t> end = shm->region_->MovePlanes(r.mutable_grid(), at);
    if (!end.ok()) return end.status();
    at = *end;
  }
  // The answer slots follow the planes.
  shm->plane_bytes_ = at;
  for (int s = slots - 1; s >= 0; --s) shm->free_.push_back(s);
  return shm;
}

int BenchSharedMemory::AcquireSlot() {
  std::lock_guard lock(mu_);
  const int slot = free_.back();
  free_.pop_back();
  return slot;
}

void BenchSharedMemory::ReleaseSlot(int slot) {
  std::lock_guard lock(mu_);
  free_.push_back(slot);
}

v1::SharedMemoryRef BenchSharedMemory::OutputRef(int slot) const {
  return region_->Ref(plane_bytes_ + slot_bytes_ * static_cast<uint64_t>(slot));
}

}  // namespace dog::dogctl
