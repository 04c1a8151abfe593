// The backend interface (DESIGN §3, §5): a Backend loads an imported model into a Model (weights
// converted and placed once, shared by every session); a Session owns the per-caller state
// (activations, stream, CUDA graphs) and runs batches. Six virtual methods in all; one of them
// (Session::TimeOnDevice) is for benchmarks and has a default.
//
// Threading: Backend and Model are thread-safe (const). A Session is used by one thread at a
// time; create one per concurrent caller — sessions of one model run concurrently.
#ifndef DOG_CORE_ENGINE_BACKEND_H_
#define DOG_CORE_ENGINE_BACKEND_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/engine/graph.h"
#include "core/engine/model_description.h"
#include "core/engine/onnx_import.h"
#include "core/grid/grid.h"

namespace dog::engine {

// Storage/compute precision of the network. kFp32 is exact float32 everywhere (on CUDA: no
// TF32); kTf32 keeps float32 storage with TF32 tensor-core math (CUDA only); kBf16 and kFp16 store
// activations and weights in 16 bits and accumulate in float32.
enum class Precision { kFp32, kTf32, kBf16, kFp16 };
const char* PrecisionName(Precision precision);
absl::StatusOr<Precision> ParsePrecision(std::string_view name);

struct LoadOptions {
  Precision precision = Precision::kFp32;
  int max_batch = 4;  // sessions preallocate for batches 1..max_batch
  int device = 0;     // device ordinal, 0..BackendInfo::device_count - 1 (cpu: only 0)
};

struct BackendInfo {
  std::string name;                   // "cpu", "cuda"
  std::string device;                 // human-readable: CPU model and ISA, or GPU 0's name
  int device_count = 1;               // devices a model can be loaded on (LoadOptions::device)
  std::vector<Precision> precisions;  // those this machine runs; the first is the default
};

// One network output of a batch, planar N x C x H x W float32.
struct Tensor {
  std::string name;
  int n = 0, c = 0, h = 0, w = 0;
  std::vector<float> data;
};

struct FrameOptions {
  float occupancy_threshold = kDefaultOccupancyThreshold;  // occupied: BetP(O) >= this
  std::optional<float> decision_threshold;  // dynamic: P(dynamic) >= this; default: the model's
  bool want_orientation = true;             // decode sin/cos when the model has heads
  // The forms of P(dynamic) the caller reads (FrameResult): the float32 plane, and the plane
  // quantised to UINT8 (q = round-half-even(255 p) clamped to [0, 255]: bit for bit what
  // EncodePlane(p, kUint8, 1 / 255, 0) gives, the answer's UINT8 encoding). A backend with a
  // device quantises there and copies back only what is wanted.
  bool want_probability = true;
  bool want_probability_uint8 = false;
};

// The frame path's answer for one grid, rows x cols row-major like the grid.
struct FrameResult {
  int rows = 0;
  int cols = 0;
  // The network's P(dynamic), before refinement. Filled when FrameOptions::want_probability;
  // otherwise it may be empty (the cpu backend always fills it).
  std::vector<float> dynamic_probability;
  // The same quantised to UINT8 (see FrameOptions); empty unless want_probability_uint8.
  std::vector<uint8_t> dynamic_probability_uint8;
  std::vector<CellLabel> labels;   // refined: dynamic only where occupied (thesis §3.1)
  std::vector<float> orientation;  // atan2(sin, cos) in (-pi, pi]; empty without heads
};

// What a loaded model is, independent of the backend.
struct ModelInfo {
  std::string backend;
  Precision precision = Precision::kFp32;
  int max_batch = 1;
  ModelDescription description;
  Shape input;  // per-sample input shape (3 x padded rows x padded cols)
  std::vector<std::string> output_names;
  std::vector<Shape> output_shapes;
  int scores_output = -1, sin_output = -1, cos_output = -1;  // indices into output_names
  bool scores_are_probabilities = false;
  int64_t macs_per_sample = 0;
  // RunFrames uploads a grid's Grid::wire_planes() (UINT8 / FLOAT16 bytes) when it has them,
  // instead of its float32 planes: callers that decode wire grids should keep them
  // (wire::KeepWirePlanes). The answer is the same either way, bit for bit.
  bool uploads_wire_planes = false;

  static ModelInfo From(const ImportedModel& model, std::string backend, const LoadOptions& opts);
};

// Device-side times of one batch (Session::TimeOnDevice), milliseconds per run, the mean over
// the repeats. Nothing here includes host work or the host <-> device copies except the two
// copy figures themselves. On the cpu backend the host is the device: engine_ms is the network
// on the session's own input buffer, nodes are oneDNN's primitives (the reorders it inserted
// included), and frame_ms, upload_ms and download_ms are 0 (not measured; no copies exist).
struct DeviceTimes {
  double engine_ms = 0;    // Run's device work: layout in, network, layout out
  double frame_ms = 0;     // RunFrames' device work: encode, network, postprocess
  double upload_ms = 0;    // RunFrames' input copy host -> device (pinned staging)
  double download_ms = 0;  // RunFrames' answer copy device -> host (pinned staging)
  struct Node {
    std::string name;  // the ONNX node's name (cpu: or "reorder <value>")
    std::string op;    // cuda: OpTypeName and, for convolutions, the path chosen at load;
                       // cpu: primitive kind and oneDNN implementation
    double ms = 0;     // this step alone (cuda: launched eagerly, launch gaps excluded)
  };
  std::vector<Node> nodes;  // every step the backend runs, in order
};

class Session {
 public:
  virtual ~Session() = default;

  // Engine only: `input` is batch x info().input planar float32; `outputs` receives every
  // network output (resized as needed, storage reused across calls). INVALID_ARGUMENT when batch
  // is outside 1..max_batch or the input size does not match.
  virtual absl::Status Run(std::span<const float> input, int batch,
                           std::vector<Tensor>& outputs) = 0;

  // Frame path: encode each grid (the model's input encoding), pad to the stride, run the
  // network, crop back, softmax, refine with the grid's occupancy, label, decode orientation.
  // Grids must have passed ValidateGrid and have the model's rows x cols; 1..max_batch grids.
  virtual absl::Status RunFrames(std::span<const Grid* const> grids, const FrameOptions& options,
                                 std::vector<FrameResult>& results) = 0;

  // Benchmarks and profiling: runs batch `batch` `repeats` times on the session's resident
  // buffers (whatever the last call left there; nothing is copied except for the two copy
  // timings) and reports device time, the figure to set against a framework's device-only time,
  // with every step's share. The default is UNIMPLEMENTED; INVALID_ARGUMENT when batch is
  // outside 1..max_batch or repeats < 1.
  virtual absl::StatusOr<DeviceTimes> TimeOnDevice(int batch, int repeats);
};

class Model {
 public:
  explicit Model(ModelInfo info) : info_(std::move(info)) {}
  virtual ~Model() = default;
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;

  const ModelInfo& info() const { return info_; }

  // A new session with all its memory allocated (and, on CUDA, its graphs captured) up front.
  virtual absl::StatusOr<std::unique_ptr<Session>> CreateSession() const = 0;

 private:
  ModelInfo info_;
};

// Host memory made directly readable by a backend's devices (Backend::PinHostMemory) for as long
// as the handle lives.
class HostMemoryPin {
 public:
  virtual ~HostMemoryPin() = default;
};

class Backend {
 public:
  virtual ~Backend() = default;

  virtual BackendInfo Describe() const = 0;

  // Page-locks `bytes` (host memory that stays mapped for the handle's life, e.g. a client's
  // shared memory) so that RunFrames copies wire planes lying in it to the device directly,
  // without staging them. Optional: the answer is the same either way. nullptr (OK) when the
  // backend has nothing to do (the default, cpu); an error leaves the memory as it was.
  // Thread-safe.
  virtual absl::StatusOr<std::unique_ptr<HostMemoryPin>> PinHostMemory(
      std::span<std::byte> bytes) const;

  // Builds the backend's executable form of `model` (weights converted once, algorithms chosen
  // once). INVALID_ARGUMENT for an unsupported precision or option; UNAVAILABLE without device.
  virtual absl::StatusOr<std::shared_ptr<const Model>> Load(const ImportedModel& model,
                                                            const LoadOptions& options) const = 0;
};

// Checks shared by every backend's Session::Run / RunFrames / TimeOnDevice.
absl::Status CheckRunArguments(const ModelInfo& info, std::span<const float> input, int batch);
absl::Status CheckFrameArguments(const ModelInfo& info, std::span<const Grid* const> grids,
                                 const FrameOptions& options);
absl::Status CheckTimeArguments(const ModelInfo& info, int batch, int repeats);

}  // namespace dog::engine

#endif  // DOG_CORE_ENGINE_BACKEND_H_
