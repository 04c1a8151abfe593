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

// Probabilities in [0, 1] as a plane of `dtype`; UNSPECIFIED selects UINT8 with scale 1/255,
// offset 0 (the request's documented default).
void SetProbabilityPlane(std::span<const float> probability, v1::PlaneDtype dtype, v1::Plane* out);

// The encoding SetProbabilityPlane uses for a requested `dtype`.
struct ProbabilityEncoding {
  PlaneDtype dtype = PlaneDtype::kUint8;
  float scale = 1.0f / 255.0f;
  float offset = 0.0f;
};
ProbabilityEncoding ProbabilityEncodingFor(v1::PlaneDtype dtype);

// Core object -> wire object (hull, centroid in metres; the per-cell index list is not sent).
void ObjectToProto(const DynamicObject& object, v1::DynamicObject* out);
// Wire object -> core object (cells stay empty; the wire does not carry them).
DynamicObject ObjectFromProto(const v1::DynamicObject& msg);

}  // namespace dog::wire

#endif  // DOG_WIRE_RESPONSE_CODEC_H_
