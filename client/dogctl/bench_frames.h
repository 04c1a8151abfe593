// The frames dogctl bench sends: the grids of a recording (with their timestamps, for replay at
// the original timing), or generated frames when no recording is given.
#ifndef DOG_CLIENT_DOGCTL_BENCH_FRAMES_H_
#define DOG_CLIENT_DOGCTL_BENCH_FRAMES_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/grid/plane_codec.h"
#include "dog/v1/inference.pb.h"

namespace dog::dogctl {

struct BenchFrames {
  std::vector<v1::InferenceRequest> requests;  // one per frame, grid set, options not yet
  std::vector<int64_t> timestamps_us;          // the grids' timestamps
};

// Up to `max_frames` grids of a recording (0: all).
absl::StatusOr<BenchFrames> LoadBenchFrames(const std::string& path, uint64_t max_frames);

// `count` synthetic rows x cols frames 100 ms apart: free space (m(F) 0.9), a static wall, and
// ten 10 x 20 cell vehicles moving at 5..12 m/s in different directions (converged particle
// statistics), deterministic for a seed. Valid DOG values (masses in [0, 1], variances > 0).
BenchFrames GenerateBenchFrames(int rows, int cols, int count, uint64_t seed);

// Re-encodes every request's grid planes as `dtype` (UINT8: one affine map per plane, as a
// sensor-side encoder would). INVALID_ARGUMENT, naming the frame, when a grid does not decode.
absl::Status SetPlaneDtype(PlaneDtype dtype, std::vector<v1::InferenceRequest>& requests);

// Mean serialized size of the requests in bytes (what each one puts on the wire before gRPC
// framing).
double MeanRequestBytes(const std::vector<v1::InferenceRequest>& requests);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_BENCH_FRAMES_H_
