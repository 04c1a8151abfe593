// Writes simulator frames as a .dogrec recording (DESIGN §4): a RecordingHeader, then per frame
// one DogGrid record followed by its GroundTruth record. Serialisation is deterministic (map
// fields sorted), the header's created_us is 0, and frame timestamps are simulation time, so the
// same simulator config gives a byte-identical file. Not thread-safe.
#ifndef DOG_SIM_DOGSIM_RECORDING_H_
#define DOG_SIM_DOGSIM_RECORDING_H_

#include <map>
#include <optional>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/grid/grid.h"
#include "core/grid/plane_codec.h"
#include "core/io/record_log.h"
#include "dog/v1/ground_truth.pb.h"
#include "dog/v1/recording.pb.h"
#include "sim/truth/ground_truth.h"

namespace dog::sim {

inline constexpr char kProducer[] = "dogsim 0.1.0";

// Ground truth -> wire message (heading plane as FLOAT32).
v1::GroundTruth TruthToProto(const GroundTruthFrame& truth,
                             PlaneDtype heading_dtype = PlaneDtype::kFloat32);

// Deterministic protobuf serialisation.
std::string SerializeDeterministic(const google::protobuf::MessageLite& msg);

class SimRecordingWriter {
 public:
  // Creates `path` (written as "<path>.partial" until Close()).
  // Grid planes and the heading plane are written as `dtype` (FLOAT32, FLOAT16 or UINT8; the
  // header's parameters get "recording.dtype").
  static absl::StatusOr<SimRecordingWriter> Create(const std::string& path,
                                                   const std::string& scenario, uint64_t seed,
                                                   std::map<std::string, std::string> parameters,
                                                   PlaneDtype dtype = PlaneDtype::kFloat32);

  absl::Status AppendFrame(const Grid& grid, const GroundTruthFrame& truth);
  absl::Status Close();
  uint64_t frames() const { return frames_; }

 private:
  SimRecordingWriter(io::RecordWriter writer, PlaneDtype dtype)
      : writer_(std::move(writer)), dtype_(dtype) {}
  io::RecordWriter writer_;
  PlaneDtype dtype_;
  uint64_t frames_ = 0;
};

}  // namespace dog::sim

#endif  // DOG_SIM_DOGSIM_RECORDING_H_
