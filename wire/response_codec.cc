#include "wire/response_codec.h"

#include <cstddef>
#include <cstring>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/grid/plane_codec.h"

namespace dog::wire {

std::string LabelsToBytes(std::span<const uint8_t> labels) {
  return std::string(reinterpret_cast<const char*>(labels.data()), labels.size());
}

absl::StatusOr<std::vector<uint8_t>> LabelsFromResponse(const v1::InferenceResponse& response) {
  const uint64_t expected = static_cast<uint64_t>(response.rows()) * response.cols();
  if (response.labels().size() != expected) {
    return absl::InvalidArgumentError(
        absl::StrCat("response.labels: expected ", expected, " bytes (", response.rows(), " x ",
                     response.cols(), "), got ", response.labels().size()));
  }
  std::vector<uint8_t> labels(response.labels().begin(), response.labels().end());
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (labels[i] > static_cast<uint8_t>(v1::CELL_CLASS_DYNAMIC)) {
      return absl::InvalidArgumentError(absl::StrCat("response.labels: cell ", i, " has class ",
                                                     labels[i], ", expected 0, 1 or 2"));
    }
  }
  return labels;
}

ProbabilityEncoding ProbabilityEncodingFor(v1::PlaneDtype dtype) {
  ProbabilityEncoding encoding;
  const auto core_dtype = static_cast<PlaneDtype>(static_cast<int>(dtype));
  if (core_dtype == PlaneDtype::kFloat32 || core_dtype == PlaneDtype::kFloat16) {
    encoding.dtype = core_dtype;
    encoding.scale = 1.0f;
  }
  return encoding;
}

namespace {

bool TakesQuantised(const ProbabilityPlanes& probability, const ProbabilityEncoding& encoding) {
  return encoding.dtype == PlaneDtype::kUint8 && encoding.scale == kUnitIntervalUint8.scale &&
         encoding.offset == kUnitIntervalUint8.offset && !probability.uint8.empty();
}

}  // namespace

void SetProbabilityPlane(const ProbabilityPlanes& probability, v1::PlaneDtype dtype,
                         v1::Plane* out) {
  out->Clear();
  const ProbabilityEncoding encoding = ProbabilityEncodingFor(dtype);
  out->set_dtype(static_cast<v1::PlaneDtype>(static_cast<int>(encoding.dtype)));
  if (encoding.dtype == PlaneDtype::kUint8) {
    out->set_scale(encoding.scale);
    out->set_offset(encoding.offset);
  }
  const std::size_t cells =
      TakesQuantised(probability, encoding) ? probability.uint8.size() : probability.values.size();
  std::string* data = out->mutable_data();
  data->resize(cells * DtypeSize(encoding.dtype));
  EncodeProbabilityInto(probability, encoding,
                        std::as_writable_bytes(std::span<char>(data->data(), data->size())));
}

bool EncodeProbabilityInto(const ProbabilityPlanes& probability,
                           const ProbabilityEncoding& encoding, std::span<std::byte> out) {
  if (!TakesQuantised(probability, encoding)) {
    return EncodePlaneInto(probability.values, encoding.dtype, encoding.scale, encoding.offset,
                           out);
  }
  if (out.size() != probability.uint8.size()) return false;
  std::memcpy(out.data(), probability.uint8.data(), out.size());
  return true;
}

void ObjectToProto(const DynamicObject& object, v1::DynamicObject* out) {
  out->Clear();
  out->set_id(object.id);
  for (const Point2& p : object.hull) {
    v1::Point2D* point = out->add_hull();
    point->set_x_m(p.x);
    point->set_y_m(p.y);
  }
  out->mutable_centroid()->set_x_m(object.centroid.x);
  out->mutable_centroid()->set_y_m(object.centroid.y);
  out->set_cell_count(static_cast<uint32_t>(object.cells.size()));
  out->mutable_mean_velocity()->set_vx_mps(object.mean_vx);
  out->mutable_mean_velocity()->set_vy_mps(object.mean_vy);
  if (object.heading_cnn_rad.has_value()) out->set_heading_cnn_rad(*object.heading_cnn_rad);
  out->set_heading_velocity_rad(object.heading_velocity_rad);
  out->set_score(object.score);
}

DynamicObject ObjectFromProto(const v1::DynamicObject& msg) {
  DynamicObject object;
  object.id = msg.id();
  object.hull.reserve(msg.hull_size());
  for (const v1::Point2D& p : msg.hull()) object.hull.push_back({p.x_m(), p.y_m()});
  object.centroid = {msg.centroid().x_m(), msg.centroid().y_m()};
  object.mean_vx = msg.mean_velocity().vx_mps();
  object.mean_vy = msg.mean_velocity().vy_mps();
  object.heading_velocity_rad = msg.heading_velocity_rad();
  if (msg.has_heading_cnn_rad()) object.heading_cnn_rad = msg.heading_cnn_rad();
  object.score = msg.score();
  return object;
}

}  // namespace dog::wire
