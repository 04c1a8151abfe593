// dog_host_path_bench: the server's per-frame host work outside the network, stage by stage, on
// one simulated 600 x 600 frame (intersection family, seed 1, labelled by the Nuss baseline):
// protobuf parse of the request, wire planes -> Grid (GridFromProto, validation included),
// clustering of the dynamic cells and object extraction (sparse, as dogserve runs it, against the
// dense plane of ids), and encoding of the answer. The clustering and object rows also run on
// `frame:1`, the first frame `dogctl bench` generates (ten vehicles; more dynamic cells, as in
// the serving tables). The peer
// measured in the same run is a memcpy of the request's plane bytes, the floor of any decoder that
// reads every byte once: each GridFromProto row reports it as `memcpy_ms` and their ratio as
// `x_memcpy`. Like dogserve, the benchmark first calls KeepFreedFrameMemory
// (server/memory_trimmer.h); DOG_BENCH_DEFAULT_ALLOCATOR=1 leaves glibc's adaptive thresholds, to
// see what they cost.
//   dog_host_path_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "client/dogctl/bench_frames.h"
#include "core/baseline/nuss_baseline.h"
#include "core/grid/grid.h"
#include "core/grid/plane_codec.h"
#include "core/grid/validate.h"
#include "core/objects/objects.h"
#include "dog/v1/inference.pb.h"
#include "server/memory_trimmer.h"
#include "sim/simulator.h"
#include "wire/grid_codec.h"
#include "wire/response_codec.h"

namespace {

// One simulated frame and its ground-truth labels, built once for every benchmark.
struct Frame {
  std::unique_ptr<dog::Grid> grid;
  std::vector<uint8_t> labels;  // dog::CellLabel per cell: the Nuss baseline's decision
};

// `grid` with the Nuss baseline's decision per cell.
Frame LabelledByBaseline(dog::Grid grid) {
  Frame out;
  out.grid = std::make_unique<dog::Grid>(std::move(grid));
  out.labels.resize(out.grid->cell_count());
  if (absl::Status s = dog::ClassifyBaseline(*out.grid, dog::BaselineParams{}, out.labels);
      !s.ok()) {
    std::fprintf(stderr, "baseline: %s\n", s.ToString().c_str());
    std::exit(1);
  }
  return out;
}

Frame Simulate() {
  dog::sim::SimulatorConfig config;
  config.scenario = "intersection";
  config.filter.persistent_particles = 500000;
  config.filter.newborn_particles = 50000;
  auto sim = dog::sim::Simulator::Create(config);
  if (!sim.ok()) {
    std::fprintf(stderr, "simulator: %s\n", sim.status().ToString().c_str());
    std::exit(1);
  }
  dog::sim::SimFrame f = (*sim)->NewFrame();
  for (int k = 0; k < 5; ++k) {
    if (absl::Status s = (*sim)->Next(&f); !s.ok()) {
      std::fprintf(stderr, "simulator: %s\n", s.ToString().c_str());
      std::exit(1);
    }
  }
  return LabelledByBaseline(std::move(f.grid));
}

const Frame& SimulatedFrame() {
  static const Frame frame = Simulate();  // built on first use, read-only afterwards
  return frame;
}

// The first frame `dogctl bench` sends by default, labelled by the Nuss baseline.
Frame BenchClientFrame() {
  const dog::dogctl::BenchFrames frames = dog::dogctl::GenerateBenchFrames(600, 600, 1, 0);
  absl::StatusOr<dog::Grid> grid = dog::wire::GridFromProto(frames.requests[0].grid());
  if (!grid.ok()) {
    std::fprintf(stderr, "bench frame: %s\n", grid.status().ToString().c_str());
    std::exit(1);
  }
  return LabelledByBaseline(*std::move(grid));
}

// frame:0 the simulated frame, frame:1 the bench client's.
const Frame& FrameArg(const benchmark::State& state) {
  static const Frame bench_frame = BenchClientFrame();  // built on first use, read-only afterwards
  return state.range(0) == 0 ? SimulatedFrame() : bench_frame;
}

double DynamicCells(const Frame& frame) {
  return static_cast<double>(std::count(frame.labels.begin(), frame.labels.end(),
                                        static_cast<uint8_t>(dog::CellLabel::kDynamic)));
}

dog::PlaneDtype DtypeArg(const benchmark::State& state) {
  return static_cast<dog::PlaneDtype>(state.range(0));
}

std::string RequestBytes(dog::PlaneDtype dtype) {
  dog::v1::InferenceRequest request;
  *request.mutable_grid() = dog::wire::GridToProto(*SimulatedFrame().grid, dtype);
  return request.SerializeAsString();
}

std::size_t PlaneBytes(dog::PlaneDtype dtype) {
  return SimulatedFrame().grid->cell_count() * dog::kNumChannels * dog::DtypeSize(dtype);
}

// Wall seconds per iteration of `state`'s loop, which started at `started`.
double SecondsPerIteration(const benchmark::State& state,
                           std::chrono::steady_clock::time_point started) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count() /
         static_cast<double>(std::max<benchmark::IterationCount>(state.iterations(), 1));
}

// Seconds per memcpy of `bytes` bytes (the floor the decoders are held against).
double MemcpySeconds(std::size_t bytes) {
  std::vector<char> from(bytes, 1), to(bytes);
  constexpr int kRepeats = 50;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < kRepeats; ++k) {
    std::memcpy(to.data(), from.data(), bytes);
    benchmark::DoNotOptimize(to.data());
    benchmark::ClobberMemory();
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / kRepeats;
}

void BM_MemcpyPlanes(benchmark::State& state) {
  const std::size_t bytes = PlaneBytes(DtypeArg(state));
  std::vector<char> from(bytes, 1), to(bytes);
  for (auto _ : state) {
    std::memcpy(to.data(), from.data(), bytes);
    benchmark::DoNotOptimize(to.data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * bytes));
}

void BM_ParseRequest(benchmark::State& state) {
  const std::string bytes = RequestBytes(DtypeArg(state));
  for (auto _ : state) {
    dog::v1::InferenceRequest request;
    benchmark::DoNotOptimize(request.ParseFromString(bytes));
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * bytes.size()));
}

void BM_GridFromProto(benchmark::State& state) {
  const dog::PlaneDtype dtype = DtypeArg(state);
  dog::v1::InferenceRequest request;
  request.ParseFromString(RequestBytes(dtype));
  const auto started = std::chrono::steady_clock::now();
  for (auto _ : state) {
    absl::StatusOr<dog::Grid> grid = dog::wire::GridFromProto(request.grid());
    if (!grid.ok()) state.SkipWithError(grid.status().ToString().c_str());
    benchmark::DoNotOptimize(grid);
  }
  const double per_frame_s = SecondsPerIteration(state, started);
  const double memcpy_s = MemcpySeconds(PlaneBytes(dtype));
  state.counters["memcpy_ms"] = memcpy_s * 1e3;
  state.counters["x_memcpy"] = per_frame_s / memcpy_s;
}

// The grid work of a Segment frame in dogserve: GridFromProto, then ExtractObjects on the
// frame's clusters. keep:1 is a cuda model's path (KeepWirePlanes::kYes: a UINT8 plane is then
// not decoded, validation reads the masses' bytes and ExtractObjects the velocities of the
// object cells only, Grid::value); keep:0 the eager path of the cpu backend and the baseline.
void BM_DecodeAndObjects(benchmark::State& state) {
  const dog::PlaneDtype dtype = DtypeArg(state);
  const auto keep =
      state.range(1) != 0 ? dog::wire::KeepWirePlanes::kYes : dog::wire::KeepWirePlanes::kNo;
  dog::v1::InferenceRequest request;
  request.ParseFromString(RequestBytes(dtype));
  const Frame& frame = SimulatedFrame();
  const std::vector<uint32_t> ids =
      *dog::ClusterDynamicCells(frame.grid->geometry(), frame.labels, dog::ClusterParams{});
  for (auto _ : state) {
    absl::StatusOr<dog::Grid> grid = dog::wire::GridFromProto(request.grid(), {}, keep);
    if (!grid.ok()) state.SkipWithError(grid.status().ToString().c_str());
    std::vector<dog::DynamicObject> objects = dog::ExtractObjects(std::as_const(*grid), ids);
    benchmark::DoNotOptimize(objects);
  }
}

// ValidateGrid's m(O) + m(F) <= 1 check on the frame's two mass planes as UINT8 bytes (1 / 255
// per step), as dogserve runs it for a cuda model's grid (CheckUint8MassSum, planes not decoded);
// `memcpy_ms` is a copy of the two planes' bytes.
void BM_CheckUint8MassSum(benchmark::State& state) {
  const dog::Grid& grid = *SimulatedFrame().grid;
  constexpr float kStep = 1.0f / 255.0f;
  const std::string occ =
      dog::EncodePlane(grid.plane(dog::Channel::kOccMass), dog::PlaneDtype::kUint8, kStep, 0.0f);
  const std::string free_mass =
      dog::EncodePlane(grid.plane(dog::Channel::kFreeMass), dog::PlaneDtype::kUint8, kStep, 0.0f);
  const dog::WirePlaneView occ_view{dog::PlaneDtype::kUint8, occ, kStep, 0.0f};
  const dog::WirePlaneView free_view{dog::PlaneDtype::kUint8, free_mass, kStep, 0.0f};
  const auto started = std::chrono::steady_clock::now();
  for (auto _ : state) {
    absl::Status s = dog::CheckUint8MassSum(occ_view, free_view, grid.geometry().cols, {}, "grid.");
    if (!s.ok()) state.SkipWithError(s.ToString().c_str());
    benchmark::DoNotOptimize(s);
  }
  const double per_frame_s = SecondsPerIteration(state, started);
  const double memcpy_s = MemcpySeconds(occ.size() + free_mass.size());
  state.counters["memcpy_ms"] = memcpy_s * 1e3;
  state.counters["x_memcpy"] = per_frame_s / memcpy_s;
}

void BM_ValidateGrid(benchmark::State& state) {
  const dog::Grid& grid = *SimulatedFrame().grid;
  for (auto _ : state) {
    absl::Status s = dog::ValidateGrid(grid);
    if (!s.ok()) state.SkipWithError(s.ToString().c_str());
  }
}

void BM_ClusterDynamicCells(benchmark::State& state) {
  const Frame& frame = FrameArg(state);
  const dog::ClusterParams params;
  for (auto _ : state) {
    auto ids = dog::ClusterDynamicCells(frame.grid->geometry(), frame.labels, params);
    benchmark::DoNotOptimize(ids);
  }
  state.counters["dynamic_cells"] = DynamicCells(frame);
}

void BM_ExtractObjects(benchmark::State& state) {
  const Frame& frame = FrameArg(state);
  const std::vector<uint32_t> ids =
      *dog::ClusterDynamicCells(frame.grid->geometry(), frame.labels, dog::ClusterParams{});
  std::size_t objects = 0;
  for (auto _ : state) {
    std::vector<dog::DynamicObject> found = dog::ExtractObjects(*frame.grid, ids);
    objects = found.size();
    benchmark::DoNotOptimize(found);
  }
  state.counters["objects"] = static_cast<double>(objects);
}

// Seconds per clustering and object extraction through the dense plane of rows * cols ids
// (ClusterDynamicCells, ExtractObjects of the plane): the peer of BM_ClusterAndObjects.
double DenseClusterAndObjectsSeconds(const Frame& frame) {
  constexpr int kRepeats = 200;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < kRepeats; ++k) {
    const std::vector<uint32_t> ids =
        *dog::ClusterDynamicCells(frame.grid->geometry(), frame.labels, dog::ClusterParams{});
    std::vector<dog::DynamicObject> found = dog::ExtractObjects(*frame.grid, ids);
    benchmark::DoNotOptimize(found);
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / kRepeats;
}

// Clustering and object extraction as dogserve runs them: the sparse form (the dynamic cells and
// their ids), against the dense plane measured in the same run (`dense_ms`, ratio `x_dense`).
void BM_ClusterAndObjects(benchmark::State& state) {
  const Frame& frame = FrameArg(state);
  std::size_t objects = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    const dog::DynamicCellClusters clusters =
        *dog::ClusterDynamicCellsSparse(frame.grid->geometry(), frame.labels, dog::ClusterParams{});
    std::vector<dog::DynamicObject> found = dog::ExtractObjects(*frame.grid, clusters);
    objects = found.size();
    benchmark::DoNotOptimize(found);
  }
  const double per_frame_s = SecondsPerIteration(state, t0);
  const double dense_s = DenseClusterAndObjectsSeconds(frame);
  state.counters["objects"] = static_cast<double>(objects);
  state.counters["dynamic_cells"] = DynamicCells(frame);
  state.counters["dense_ms"] = dense_s * 1e3;
  state.counters["x_dense"] = per_frame_s / dense_s;
}

void BM_EncodeResponse(benchmark::State& state) {
  const Frame& frame = SimulatedFrame();
  const std::vector<uint32_t> ids =
      *dog::ClusterDynamicCells(frame.grid->geometry(), frame.labels, dog::ClusterParams{});
  const std::vector<dog::DynamicObject> objects = dog::ExtractObjects(*frame.grid, ids);
  const std::vector<float> probability(frame.labels.size(), 0.25f);
  std::size_t bytes = 0;
  for (auto _ : state) {
    dog::v1::InferenceResponse response;
    response.set_labels(dog::wire::LabelsToBytes(frame.labels));
    dog::wire::SetProbabilityPlane({.values = probability}, dog::v1::PLANE_DTYPE_UINT8,
                                   response.mutable_dynamic_probability());
    for (const dog::DynamicObject& object : objects) {
      dog::wire::ObjectToProto(object, response.add_objects());
    }
    std::string wire = response.SerializeAsString();
    bytes = wire.size();
    benchmark::DoNotOptimize(wire);
  }
  state.counters["bytes"] = static_cast<double>(bytes);
}

void Dtypes(benchmark::internal::Benchmark* b) {
  b->ArgName("dtype")
      ->Arg(static_cast<int>(dog::PlaneDtype::kUint8))
      ->Arg(static_cast<int>(dog::PlaneDtype::kFloat16))
      ->Arg(static_cast<int>(dog::PlaneDtype::kFloat32))
      ->Unit(benchmark::kMillisecond);
}

BENCHMARK(BM_MemcpyPlanes)->Apply(Dtypes);
BENCHMARK(BM_ParseRequest)->Apply(Dtypes);
BENCHMARK(BM_GridFromProto)->Apply(Dtypes);
BENCHMARK(BM_DecodeAndObjects)
    ->ArgNames({"dtype", "keep"})
    ->ArgsProduct({{3, 2, 1}, {0, 1}})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CheckUint8MassSum)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ValidateGrid)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClusterDynamicCells)
    ->ArgName("frame")
    ->DenseRange(0, 1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ExtractObjects)->ArgName("frame")->DenseRange(0, 1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClusterAndObjects)->ArgName("frame")->DenseRange(0, 1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EncodeResponse)->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  const char* keep_default = std::getenv("DOG_BENCH_DEFAULT_ALLOCATOR");
  const bool kept = (keep_default == nullptr || std::strcmp(keep_default, "1") != 0) &&
                    dog::server::KeepFreedFrameMemory();
  std::printf("allocator: %s\n", kept ? "KeepFreedFrameMemory (as dogserve)"
                                      : "glibc defaults (adaptive mmap and trim thresholds)");
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
