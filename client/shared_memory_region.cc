#include "client/shared_memory_region.h"

#include <array>
#include <cstring>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace dog::client {
namespace {

std::array<v1::Plane*, 7> PlanesOf(v1::DogGrid* grid) {
  return {grid->mutable_occ_mass(), grid->mutable_free_mass(), grid->mutable_vel_x(),
          grid->mutable_vel_y(),    grid->mutable_var_vx(),    grid->mutable_var_vy(),
          grid->mutable_cov_vxy()};
}

}  // namespace

absl::StatusOr<std::unique_ptr<SharedMemoryRegion>> SharedMemoryRegion::Create(
    const DogClient& client, const std::string& name, uint64_t size) {
  absl::StatusOr<io::SharedMemoryFile> file = io::SharedMemoryFile::Create(name, size);
  if (!file.ok()) return file.status();
  if (absl::Status s = client.RegisterSharedMemory(name, file->path(), size); !s.ok()) return s;
  return std::unique_ptr<SharedMemoryRegion>(
      new SharedMemoryRegion(client, name, *std::move(file)));
}

SharedMemoryRegion::~SharedMemoryRegion() { (void)client_->UnregisterSharedMemory(name_); }

absl::StatusOr<uint64_t> SharedMemoryRegion::MovePlanes(v1::DogGrid* grid, uint64_t offset) const {
  uint64_t total = 0;
  for (v1::Plane* plane : PlanesOf(grid)) total += plane->data().size();
  if (offset > size() || total > size() - offset) {
    return absl::InvalidArgumentError(absl::StrCat("shared memory '", name_, "': ", total,
                                                   " plane bytes from offset ", offset,
                                                   " do not fit its ", size(), " bytes"));
  }
  const uint64_t end = offset + total;
  uint64_t at = offset;
  for (v1::Plane* plane : PlanesOf(grid)) {
    if (plane->data().empty()) continue;
    std::memcpy(bytes().data() + at, plane->data().data(), plane->data().size());
    *plane->mutable_shared_memory() = Ref(at);
    at += plane->data().size();
    plane->clear_data();
  }
  return end;
}

v1::SharedMemoryRef SharedMemoryRegion::Ref(uint64_t offset) const {
  v1::SharedMemoryRef ref;
  ref.set_region(name_);
  ref.set_offset(offset);
  return ref;
}

absl::StatusOr<std::span<const std::byte>> SharedMemoryRegion::Bytes(const v1::SharedMemoryRef& ref,
                                                                     uint64_t length) const {
  if (ref.region() != name_) {
    return absl::InvalidArgumentError(absl::StrCat("shared memory: the reference names region '",
                                                   ref.region(), "', not '", name_, "'"));
  }
  if (ref.offset() > size() || length > size() - ref.offset()) {
    return absl::InvalidArgumentError(absl::StrCat("shared memory '", name_, "': ", length,
                                                   " bytes at offset ", ref.offset(),
                                                   " lie outside its ", size(), " bytes"));
  }
  return std::span<const std::byte>(bytes().subspan(ref.offset(), length));
}

absl::StatusOr<std::span<const uint8_t>> SharedMemoryRegion::Labels(
    const v1::InferenceResponse& response) const {
  if (!response.has_labels_shared_memory()) {
    return absl::InvalidArgumentError(
        "response.labels_shared_memory: not set (the request named no output_shared_memory)");
  }
  absl::StatusOr<std::span<const std::byte>> bytes = Bytes(
      response.labels_shared_memory(), static_cast<uint64_t>(response.rows()) * response.cols());
  if (!bytes.ok()) return bytes.status();
  return std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(bytes->data()), bytes->size());
}

}  // namespace dog::client
