#include "server/shared_memory_frame.h"

#include <cstring>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/grid/plane_codec.h"

namespace dog::server {
namespace {

absl::Status SharedMemoryOff(std::string_view field) {
  return absl::FailedPreconditionError(
      absl::StrCat(std::string(field),
                   ": shared memory is off on this server (start it with --shared-memory true)"));
}

void PointAt(const SharedMemoryOutput& out, uint64_t offset, v1::SharedMemoryRef* ref) {
  ref->set_region(out.name);
  ref->set_offset(offset);
}

}  // namespace

absl::StatusOr<wire::SharedPlaneBytes> ResolveSharedPlane(const SharedMemoryRegistry* registry,
                                                          const v1::SharedMemoryRef& ref,
                                                          uint64_t length, std::string_view field) {
  if (registry == nullptr) return SharedMemoryOff(field);
  absl::StatusOr<std::shared_ptr<const SharedRegion>> region =
      registry->Find(ref.region(), absl::StrCat(std::string(field), ".region"));
  if (!region.ok()) return region.status();
  absl::StatusOr<std::span<std::byte>> bytes =
      SliceOf(**region, ref.region(), ref.offset(), length, field);
  if (!bytes.ok()) return bytes.status();
  return wire::SharedPlaneBytes{
      std::string_view(reinterpret_cast<const char*>(bytes->data()), bytes->size()),
      *std::move(region)};
}

absl::StatusOr<SharedMemoryOutput> PrepareSharedMemoryOutput(const SharedMemoryRegistry* registry,
                                                             v1::Task task,
                                                             const v1::InferenceRequest& request) {
  SharedMemoryOutput out;
  if (!request.has_output_shared_memory()) return out;
  constexpr std::string_view kField = "output_shared_memory";
  if (registry == nullptr) return SharedMemoryOff(kField);
  const v1::SharedMemoryRef& ref = request.output_shared_memory();
  absl::StatusOr<std::shared_ptr<const SharedRegion>> region =
      registry->Find(ref.region(), absl::StrCat(std::string(kField), ".region"));
  if (!region.ok()) return region.status();
  const uint64_t cells = static_cast<uint64_t>(request.grid().rows()) * request.grid().cols();
  out.encoding = wire::ProbabilityEncodingFor(request.probability_dtype());
  const uint64_t probability_bytes = task != v1::TASK_BASELINE && !request.omit_probability()
                                         ? cells * DtypeSize(out.encoding.dtype)
                                         : 0;
  const uint64_t orientation_bytes = task == v1::TASK_ORIENT && request.include_orientation_plane()
                                         ? cells * DtypeSize(PlaneDtype::kFloat32)
                                         : 0;
  // Checked before the offsets are added up: offset + length cannot wrap once it fits.
  if (absl::StatusOr<std::span<std::byte>> all =
          SliceOf(**region, ref.region(), ref.offset(),
                  cells + probability_bytes + orientation_bytes, kField);
      !all.ok()) {
    return all.status();
  }
  out.labels_offset = ref.offset();
  out.probability_offset = out.labels_offset + cells;
  out.orientation_offset = out.probability_offset + probability_bytes;
  out.end = out.orientation_offset + orientation_bytes;
  out.region = *std::move(region);
  out.name = ref.region();
  return out;
}

void SharedMemoryOutput::Write(std::span<const uint8_t> labels,
                               const wire::ProbabilityPlanes& probability,
                               std::span<const float> orientation,
                               v1::InferenceResponse* response) const {
  const std::span<std::byte> bytes = region->bytes();
  std::memcpy(bytes.data() + labels_offset, labels.data(), labels.size());
  PointAt(*this, labels_offset, response->mutable_labels_shared_memory());
  if (!probability.empty() && orientation_offset > probability_offset) {
    v1::Plane* plane = response->mutable_dynamic_probability();
    plane->set_dtype(static_cast<v1::PlaneDtype>(static_cast<int>(encoding.dtype)));
    if (encoding.dtype == PlaneDtype::kUint8) {
      plane->set_scale(encoding.scale);
      plane->set_offset(encoding.offset);
    }
    wire::EncodeProbabilityInto(
        probability, encoding,
        bytes.subspan(probability_offset, orientation_offset - probability_offset));
    PointAt(*this, probability_offset, plane->mutable_shared_memory());
  }
  if (!orientation.empty() && end > orientation_offset) {
    v1::Plane* plane = response->mutable_orientation();
    plane->set_dtype(v1::PLANE_DTYPE_FLOAT32);
    EncodePlaneInto(orientation, PlaneDtype::kFloat32, 1.0f, 0.0f,
                    bytes.subspan(orientation_offset, end - orientation_offset));
    PointAt(*this, orientation_offset, plane->mutable_shared_memory());
  }
}

}  // namespace dog::server
