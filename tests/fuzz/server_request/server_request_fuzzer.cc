// Fuzz target: bytes -> dog.v1.InferenceRequest (and StreamRequest) -> the server's full
// per-frame path (model resolution, parameter checks, grid decoding and validation, baseline,
// clustering, response encoding, metrics) in process, without a network. Must never crash; every
// input must be answered with a status.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <utility>

#include "dog/v1/inference.pb.h"
#include "server/config.h"
#include "server/inference_handler.h"
#include "server/metrics.h"
#include "server/model_registry.h"
#include "server/registry_setup.h"
#include "server/stage_clock.h"

namespace {

// Built once per fuzzing process; the handler is stateless apart from the metrics it counts.
struct Harness {
  Harness() {
    auto built = dog::server::BuildModelRegistry(dog::server::ServerConfig{});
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
  }
  dog::v1::StreamRequest frame;
  if (frame.ParseFromArray(data, static_cast<int>(size))) Run(frame.task(), frame.request());
  return 0;
}
