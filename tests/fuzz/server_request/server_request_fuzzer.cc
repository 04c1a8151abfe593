// Fuzz target: bytes -> dog.v1.InferenceRequest (and StreamRequest) -> the server's full
// per-frame path (model resolution, parameter checks, grid decoding and validation, baseline,
// CNN pre- and post-processing with orientation, clustering, response encoding, metrics) in
// process, without a network. Must never crash; every input must be answered with a status.
//
// The server serves the Nuss baseline and the engine fixture alex_fcn4s_orient (60 x 90 grids,
// random weights, cpu backend) as "fixture", copied into a scratch model repository at start.
// Shared memory is on, with one registered region "r" of kRegionBytes, zeroed before every
// input (planes that refer to it read zeros: a valid empty grid), so references in the input
// reach the resolver and answers that name an output region are written into it.
#include <unistd.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <utility>

#include "core/io/shared_memory.h"
#include "dog/v1/inference.pb.h"
#include "server/config.h"
#include "server/inference_handler.h"
#include "server/metrics.h"
#include "server/model_manager.h"
#include "server/model_registry.h"
#include "server/registry_setup.h"
#include "server/shared_memory_registry.h"
#include "server/stage_clock.h"
#include "server/worker_pool.h"

namespace {

#ifndef DOG_SOURCE_DIR
#error "DOG_SOURCE_DIR must name the source tree (tests/fuzz/server_request/CMakeLists.txt)"
#endif

// A model repository <tmp>/server_request_fuzzer.<pid>/fixture/1/model.onnx, removed at exit.
std::string MakeModelRepository() {
  namespace fs = std::filesystem;
  static const fs::path dir =
      fs::temp_directory_path() / ("server_request_fuzzer." + std::to_string(getpid()));
  fs::create_directories(dir / "fixture" / "1");
  fs::copy_file(fs::path(DOG_SOURCE_DIR) / "tests/fixtures/models/alex_fcn4s_orient/model.onnx",
                dir / "fixture" / "1" / "model.onnx", fs::copy_options::overwrite_existing);
  std::atexit([] {
    std::error_code ec;
    fs::remove_all(dir, ec);
  });
  return dir.string();
}

// Built once per fuzzing process; the handler is stateless apart from the metrics it counts.
struct Harness {
  Harness() {
    dog::server::ServerConfig config;
    config.models_dir = MakeModelRepository();
    config.backend = "cpu";
    dog::server::ModelSpec spec;
    spec.name = "fixture";
    spec.max_batch = 1;  // one frame per engine call, no waiting for a batch to fill
    spec.max_queue_delay_us = 0;
    config.models.push_back(spec);
    auto built = dog::server::BuildModelRegistry(config);
    if (!built.ok()) std::abort();
    registry = std::move(*built);
    // The fixture is loaded and warmed up as dogserve loads models. A build without the cpu
    // backend (no oneDNN) fails to load it: the baseline is fuzzed alone then.
    pool = std::make_unique<dog::server::WorkerPool>(1, 64);
    manager = std::make_unique<dog::server::ModelManager>(
        registry.get(), &metrics,
        [p = pool.get()](absl::AnyInvocable<void() &&> task) { p->Submit(std::move(task)); },
        [](const std::string& line) {
          std::fprintf(stderr, "server_request_fuzzer: %s\n", line.c_str());
        });
    manager->ApplyConfig(config);
    auto file = dog::io::SharedMemoryFile::Create("fuzz", kRegionBytes);
    if (!file.ok()) std::abort();
    region = std::make_unique<dog::io::SharedMemoryFile>(*std::move(file));
    dog::v1::RegisterSharedMemoryRequest r;
    r.set_name("r");
    r.set_path(region->path());
    r.set_byte_size(kRegionBytes);
    if (!shared_memory.Register(r).ok()) std::abort();
    handler = std::make_unique<dog::server::InferenceHandler>(*registry, metrics, &shared_memory);
  }
  ~Harness() {
    manager->DrainAll();
    pool->Shutdown();
  }
  static constexpr uint64_t kRegionBytes = 256 << 10;
  dog::server::ServerMetrics metrics;
  std::unique_ptr<dog::server::ModelRegistry> registry;
  std::unique_ptr<dog::server::WorkerPool> pool;  // the CNN's post-processing
  std::unique_ptr<dog::server::ModelManager> manager;
  std::unique_ptr<dog::io::SharedMemoryFile> region;  // the client's side of "r"
  dog::server::SharedMemoryRegistry shared_memory;
  std::unique_ptr<dog::server::InferenceHandler> handler;
};

const Harness& GetHarness() {
  static const Harness harness;
  return harness;
}

// A success must be a consistent answer: rows x cols labels in the response, or in "r".
bool ConsistentLabels(const dog::v1::InferenceResponse& response) {
  const uint64_t cells = static_cast<uint64_t>(response.rows()) * response.cols();
  if (!response.has_labels_shared_memory()) return response.labels().size() == cells;
  const dog::v1::SharedMemoryRef& ref = response.labels_shared_memory();
  return response.labels().empty() && ref.region() == "r" &&
         ref.offset() <= Harness::kRegionBytes && cells <= Harness::kRegionBytes - ref.offset();
}

void Run(dog::v1::Task task, const dog::v1::InferenceRequest& request) {
  const auto now = std::chrono::steady_clock::now();
  dog::v1::InferenceResponse response;
  const dog::server::FrameOutcome outcome =
      GetHarness().handler->Handle(task, "Fuzz", request, now, now, &response);
  if (outcome.status.ok()) {
    if (!ConsistentLabels(response)) std::abort();
  } else if (outcome.status.message().empty()) {
    std::abort();  // every error names what is wrong
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<std::byte> region = GetHarness().region->bytes();
  std::memset(region.data(), 0, region.size());  // no state from earlier inputs
  dog::v1::InferenceRequest request;
  if (request.ParseFromArray(data, static_cast<int>(size))) {
    Run(dog::v1::TASK_BASELINE, request);
    Run(dog::v1::TASK_SEGMENT, request);
    Run(dog::v1::TASK_ORIENT, request);
  }
  dog::v1::StreamRequest frame;
  if (frame.ParseFromArray(data, static_cast<int>(size))) Run(frame.task(), frame.request());
  return 0;
}
