// Typed form of a model's ONNX metadata_props (the dog.* keys of docs/model-format.md, DESIGN §4).
#ifndef DOG_CORE_ENGINE_MODEL_DESCRIPTION_H_
#define DOG_CORE_ENGINE_MODEL_DESCRIPTION_H_

#include <map>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/grid/encoding.h"

namespace dog::engine {

enum class Architecture {
  kVggFcn32s,
  kVggFcn16s,
  kVggFcn8s,
  kAlexFcn32s,
  kAlexFcn16s,
  kAlexFcn4s,
};
// "vgg_fcn32s", ... (the dog.architecture spelling).
const char* ArchitectureName(Architecture arch);

// What follows the orientation branch (thesis Figure 3.7): none, tanh or a linear output.
enum class OrientationHeads { kNone, kTanh, kLinear };
const char* OrientationHeadsName(OrientationHeads heads);

struct ModelDescription {
  int format_version = 1;
  Architecture architecture = Architecture::kVggFcn32s;
  InputEncoding encoding;  // dog.input_encoding, dog.input_range, dog.discretized_8bit
  int rows = 0;            // grid size the model serves
  int cols = 0;
  int stride = 32;  // rows/cols are padded up to a multiple of this before the network
  std::vector<std::string> classes;  // index = channel of the "scores" output
  int dynamic_class = -1;            // index of "dynamic" in classes
  OrientationHeads orientation_heads = OrientationHeads::kNone;
  float decision_threshold = 0.5f;  // dynamic when P(dynamic) >= this
  std::string training_data;
  std::map<std::string, double> metrics;     // dog.metrics "name=value;..." (may be empty)
  std::map<std::string, std::string> extra;  // every other metadata entry, verbatim

  int padded_rows() const { return (rows + stride - 1) / stride * stride; }
  int padded_cols() const { return (cols + stride - 1) / stride * stride; }
  bool has_orientation() const { return orientation_heads != OrientationHeads::kNone; }
};

// Parses the metadata_props map. INVALID_ARGUMENT naming the key and the expected value when a
// required key is missing or malformed, or when the values contradict each other.
absl::StatusOr<ModelDescription> ParseModelDescription(
    const std::map<std::string, std::string>& props);

// The inverse (used by tests and tools); round-trips through ParseModelDescription.
std::map<std::string, std::string> ToMetadataProps(const ModelDescription& desc);

}  // namespace dog::engine

#endif  // DOG_CORE_ENGINE_MODEL_DESCRIPTION_H_
