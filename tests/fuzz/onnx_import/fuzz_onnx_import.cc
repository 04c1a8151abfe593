// Fuzz target: arbitrary bytes as an ONNX model file. The importer must return a status, never
// crash, hang or read out of bounds; a model it accepts must describe itself consistently.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "core/engine/onnx_import.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto model = dog::engine::ImportOnnx(std::string_view(reinterpret_cast<const char*>(data), size));
  if (model.ok()) {
    const auto& g = model->graph;
    if (model->scores_output < 0 || g.outputs.empty() || g.input < 0) std::abort();
    for (const auto& n : g.nodes) {
      if (n.output < 0 || static_cast<std::size_t>(n.output) >= g.values.size()) std::abort();
    }
    (void)g.MacsPerSample();
  }
  return 0;
}
