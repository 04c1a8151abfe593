// Fuzz target: bytes -> dog.v1.InferenceRequest (and StreamRequest) -> the server's full
// per-frame path (model resolution, parameter checks, grid decoding and validation, baseline,
// CNN pre- and post-processing with orientation, clustering, response encoding, metrics) in
// process, without a network. Must never crash; every input must be answered with a status.
//
// The server serves the Nuss baseline and the engine fixture alex_fcn4s_orient (60 x 90 grids,
// random weights, cpu backend) as "fixture", copied into a scratch model repository at start.
#include <unistd.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>

#include "dog/v1/inference.pb.h"
#include "server/config.h"
#include "server/inference_handler.h"
#include "server/metrics.h"
#include "server/model_registry.h"
#include "server/registry_setup.h"
#include "server/stage_clock.h"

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
    if (!built.ok()) {
      // A build without the cpu backend (no oneDNN) has no CNN model: fuzz the baseline alone.
      std::fprintf(stderr, "server_request_fuzzer: no CNN model (%s); baseline only\n",
                   std::string(built.status().message()).c_str());
      built = dog::server::BuildModelRegistry(dog::server::ServerConfig{});
    }
    if (!built.ok()) std::abort();
    registry = std::move(*built);
    handler = std::make_unique<dog::server::InferenceHandler>(*registry, metrics);
  }
  dog::server::ServerMetrics metrics;
  std::unique_ptr<dog::server::ModelRegistry> registry;
  std::unique_ptr<dog::server::InferenceHandler> handler;
};

const Harness& GetHarness() {
  static const Harness harness;
  return harness;
}

void Run(dog::v1::Task task, const dog::v1::InferenceRequest& request) {
  const auto now = std::chrono::steady_clock::now();
  dog::v1::InferenceResponse response;
  const dog::server::FrameOutcome outcome =
      GetHarness().handler->Handle(task, "Fuzz", request, now, now, &response);
  if (outcome.status.ok()) {
    // A success must be a consistent answer.
    if (response.labels().size() != static_cast<std::size_t>(response.rows()) * response.cols()) {
      std::abort();
    }
  } else if (outcome.status.message().empty()) {
    std::abort();  // every error names what is wrong
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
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
