// A shared-memory region of this process registered with a dogserve on the same host (the
// server runs with shared-memory: true): requests place their planes in it and answers write
// their labels and planes into it, so neither travels through gRPC (docs/shared-memory.md).
//
// Protocol: the bytes a request names must not change until its answer has arrived, and the
// bytes an answer wrote are the client's to read until it sends another request naming them.
// Regions are a sealed memfd (io::SharedMemoryFile) that the server maps by path.
// Thread-safe: MovePlanes, Ref, Bytes and Labels may run concurrently on disjoint offsets.
#ifndef DOG_CLIENT_SHARED_MEMORY_REGION_H_
#define DOG_CLIENT_SHARED_MEMORY_REGION_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "absl/status/statusor.h"
#include "client/dog_client.h"
#include "core/io/shared_memory.h"
#include "dog/v1/inference.pb.h"

namespace dog::client {

class SharedMemoryRegion {
 public:
  // Creates a memfd of `size` bytes and registers it under `name` with the server `client`
  // talks to. `client` must outlive the region (its destructor unregisters through it). The
  // server's errors pass through (FAILED_PRECONDITION: shared memory is off; PERMISSION_DENIED: the
  // client is not on the server's host; ALREADY_EXISTS: name in use).
  static absl::StatusOr<std::unique_ptr<SharedMemoryRegion>> Create(const DogClient& client,
                                                                    const std::string& name,
                                                                    uint64_t size);
  SharedMemoryRegion(const SharedMemoryRegion&) = delete;
  SharedMemoryRegion& operator=(const SharedMemoryRegion&) = delete;
  // Unregisters (best effort: a server that is gone has nothing to forget) and unmaps.
  ~SharedMemoryRegion();

  // Copies the bytes of every plane of `grid` that carries data into the region, one after the
  // other from `offset`, and makes the planes refer to them (data cleared). Returns the offset
  // after the last byte written; INVALID_ARGUMENT, changing nothing, when they do not fit.
  absl::StatusOr<uint64_t> MovePlanes(v1::DogGrid* grid, uint64_t offset) const;

  // A reference to `offset` of this region (e.g. for InferenceRequest.output_shared_memory).
  v1::SharedMemoryRef Ref(uint64_t offset) const;

  // The `length` bytes `ref` names; INVALID_ARGUMENT when it names another region or bytes
  // outside this one.
  absl::StatusOr<std::span<const std::byte>> Bytes(const v1::SharedMemoryRef& ref,
                                                   uint64_t length) const;
  // The labels of an answer to a request that named output_shared_memory in this region:
  // rows * cols bytes, each a dog.v1.CellClass value (not re-checked).
  absl::StatusOr<std::span<const uint8_t>> Labels(const v1::InferenceResponse& response) const;

  const std::string& name() const { return name_; }
  uint64_t size() const { return file_.size(); }
  std::span<std::byte> bytes() const { return file_.bytes(); }

 private:
  SharedMemoryRegion(const DogClient& client, std::string name, io::SharedMemoryFile file)
      : client_(&client), name_(std::move(name)), file_(std::move(file)) {}

  const DogClient* client_;
  std::string name_;
  io::SharedMemoryFile file_;
};

}  // namespace dog::client

#endif  // DOG_CLIENT_SHARED_MEMORY_REGION_H_
