#include "server/shared_memory_registry.h"

#include <algorithm>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"

namespace dog::server {
namespace {

constexpr std::size_t kMaxNameLength = 64;

bool IsNameChar(char c) { return absl::ascii_isalnum(c) || c == '.' || c == '_' || c == '-'; }

absl::Status CheckName(std::string_view name) {
  if (name.empty() || name.size() > kMaxNameLength) {
    return absl::InvalidArgumentError(
        absl::StrCat("name: expected 1 to ", kMaxNameLength, " characters, got ", name.size()));
  }
  for (char c : name) {
    if (!IsNameChar(c)) {
      return absl::InvalidArgumentError(
          absl::StrCat("name: expected only [A-Za-z0-9._-], got '", std::string(name), "'"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status SharedMemoryRegistry::Register(const v1::RegisterSharedMemoryRequest& request) {
  if (absl::Status s = CheckName(request.name()); !s.ok()) return s;
  if (request.path().empty()) {
    return absl::InvalidArgumentError("path: required (/proc/<pid>/fd/<fd> of a sealed memfd)");
  }
  {
    std::lock_guard lock(mu_);
    if (regions_.contains(request.name())) {
      return absl::AlreadyExistsError(
          absl::StrCat("name: a region '", request.name(),
                       "' is already registered (UnregisterSharedMemory it first)"));
    }
    if (regions_.size() >= limits_.max_regions) {
      return absl::ResourceExhaustedError(absl::StrCat(
          "shared memory: ", limits_.max_regions, " regions are registered, the most allowed"));
    }
  }
  // Opened outside the lock: the file system may be slow, and lookups must not wait for it.
  absl::StatusOr<SharedRegion> file = SharedRegion::Open(request.path(), request.byte_size());
  if (!file.ok()) return file.status();
  const uint64_t size = file->size();
  bool pin = false;
  {
    // The bytes are reserved before the slow part (page-locking takes a moment per GiB).
    std::lock_guard lock(mu_);
    if (total_bytes_ + size > limits_.max_bytes) {
      return absl::ResourceExhaustedError(
          absl::StrCat("byte_size: ", size, " more bytes would exceed the ", limits_.max_bytes,
                       " bytes allowed for all regions (", total_bytes_, " registered)"));
    }
    total_bytes_ += size;
    pin = pinner_ != nullptr && pinned_bytes_ + size <= limits_.max_pinned_bytes;
    if (pin) pinned_bytes_ += size;
  }
  auto held = std::make_shared<PinnedRegion>(PinnedRegion{*std::move(file), nullptr});
  if (pin) {
    absl::StatusOr<std::unique_ptr<engine::HostMemoryPin>> pinned = pinner_(held->file.bytes());
    if (pinned.ok()) held->pin = *std::move(pinned);
  }
  const bool pinned = held->pin != nullptr;
  std::shared_ptr<const SharedRegion> region(held, &held->file);
  std::lock_guard lock(mu_);
  if (pin && !pinned) pinned_bytes_ -= size;
  if (regions_.contains(request.name())) {
    total_bytes_ -= size;
    if (pinned) pinned_bytes_ -= size;
    return absl::AlreadyExistsError(
        absl::StrCat("name: a region '", request.name(), "' is already registered"));
  }
  regions_.emplace(request.name(), Entry{std::move(region), pinned});
  return absl::OkStatus();
}

absl::Status SharedMemoryRegistry::Unregister(std::string_view name) {
  std::lock_guard lock(mu_);
  auto it = regions_.find(name);
  if (it == regions_.end()) {
    return absl::NotFoundError(
        absl::StrCat("name: no shared-memory region '", std::string(name), "'"));
  }
  total_bytes_ -= it->second.region->size();
  if (it->second.pinned) pinned_bytes_ -= it->second.region->size();
  regions_.erase(it);
  return absl::OkStatus();
}

absl::StatusOr<std::shared_ptr<const SharedRegion>> SharedMemoryRegistry::Find(
    std::string_view name, std::string_view field) const {
  std::lock_guard lock(mu_);
  auto it = regions_.find(name);
  if (it == regions_.end()) {
    return absl::NotFoundError(absl::StrCat(std::string(field), ": no shared-memory region '",
                                            std::string(name),
                                            "' is registered (RegisterSharedMemory)"));
  }
  return it->second.region;
}

std::size_t SharedMemoryRegistry::size() const {
  std::lock_guard lock(mu_);
  return regions_.size();
}

uint64_t SharedMemoryRegistry::total_bytes() const {
  std::lock_guard lock(mu_);
  return total_bytes_;
}

std::size_t SharedMemoryRegistry::pinned() const {
  std::lock_guard lock(mu_);
  return static_cast<std::size_t>(std::count_if(
      regions_.begin(), regions_.end(), [](const auto& entry) { return entry.second.pinned; }));
}

absl::StatusOr<std::span<std::byte>> SliceOf(const SharedRegion& region, std::string_view name,
                                             uint64_t offset, uint64_t length,
                                             std::string_view field) {
  if (offset > region.size() || length > region.size() - offset) {
    return absl::InvalidArgumentError(absl::StrCat(
        std::string(field), ".offset: expected offset + ", length, " bytes within region '",
        std::string(name), "' of ", region.size(), " bytes, got offset ", offset));
  }
  return region.bytes().subspan(offset, length);
}

}  // namespace dog::server
