// Conversion of inference results (core types) to and from dog.v1.InferenceResponse parts: label
// bytes, the dynamic-probability plane and dynamic objects. Used by server/ (encode) and client/
// (decode).
#ifndef DOG_WIRE_RESPONSE_CODEC_H_
#define DOG_WIRE_RESPONSE_CODEC_H_

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/grid/plane_codec.h"
#include "core/objects/objects.h"
#include "dog/v1/grid.pb.h"
#include "dog/v1/ground_truth.pb.h"
#include "dog/v1/inference.pb.h"

namespace dog::wire {

// One byte per cell, each a dog.v1.CellClass value.
std::string LabelsToBytes(std::span<const uint8_t> labels);

// Labels of a response: INVALID_ARGUMENT unless there are rows * cols bytes, each 0, 1 or 2.
absl::StatusOr<std::vector<uint8_t>> LabelsFromResponse(const v1::InferenceResponse& response);

// The encoding of the probability plane for a requested `dtype`: UNSPECIFIED selects UINT8 with
// scale 1/255, offset 0 (kUnitIntervalUint8, the request's documented default).
struct ProbabilityEncoding {
  PlaneDtype dtype = PlaneDtype::kUint8;
  float scale = kUnitIntervalUint8.scale;
  float offset = kUnitIntervalUint8.offset;
};
ProbabilityEncoding ProbabilityEncodingFor(v1::PlaneDtype dtype);

// P(dynamic) of one answer, as a servable produced it: the float32 values and/or the same already
// quantised to UINT8 with kUnitIntervalUint8 (bit for bit EncodePlane of the values). Either may
// be empty; a UINT8 answer is taken from `uint8` when it is there.
struct ProbabilityPlanes {
  std::span<const float> values;
  std::span<const uint8_t> uint8;

  bool empty() const { return values.empty() && uint8.empty(); }
};

// Probabilities in [0, 1] as a plane of `dtype` (see ProbabilityEncodingFor).
void SetProbabilityPlane(const ProbabilityPlanes& probability, v1::PlaneDtype dtype,
                         v1::Plane* out);
// The plane's bytes in `encoding` written into `out`, which must hold exactly cells *
// DtypeSize(encoding.dtype) bytes (e.g. a region of shared memory); false, writing nothing,
// when it does not.
bool EncodeProbabilityInto(const ProbabilityPlanes& probability,
                           const ProbabilityEncoding& encoding, std::span<std::byte> out);

// Core object -> wire object (hull, centroid in metres; the per-cell index list is not sent).
void ObjectToProto(const DynamicObject& object, v1::DynamicObject* out);
// Wire object -> core object (cells stay empty; the wire does not carry them).
DynamicObject ObjectFromProto(const v1::DynamicObject& msg);

}  // namespace dog::wire

#endif  // DOG_WIRE_RESPONSE_CODEC_H_
