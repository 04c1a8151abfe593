// Fuzz target: a model's ONNX metadata_props -> dog::engine::ParseModelDescription. The map comes
// from an untrusted model file; the parser must answer every input with a description or an
// INVALID_ARGUMENT that names the key, and an accepted description must keep the documented
// ranges (docs/model-format.md) and survive ToMetadataProps -> ParseModelDescription.
//
// Input: text, one entry per line, "key=value" split at the first '=' (a line without '=' is a
// key with an empty value). A repeated key keeps its first value (ImportOnnx rejects repeats
// before parsing, so the parser itself only ever sees unique keys).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <string_view>

#include "core/engine/model_description.h"
#include "core/grid/encoding.h"

namespace {

void Require(bool condition, const char* what) {
  if (!condition) {
    std::fprintf(stderr, "model_metadata_fuzzer: invariant violated: %s\n", what);
    std::abort();
  }
}

bool Near(double a, double b) { return std::fabs(a - b) <= 1e-5 * std::fmax(1.0, std::fabs(a)); }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  std::map<std::string, std::string> props;
  while (!text.empty()) {
    const std::size_t eol = text.find('\n');
    const std::string_view line = text.substr(0, eol);
    text.remove_prefix(eol == std::string_view::npos ? text.size() : eol + 1);
    const std::size_t eq = line.find('=');
    props.emplace(std::string(line.substr(0, eq)),
                  eq == std::string_view::npos ? std::string() : std::string(line.substr(eq + 1)));
  }

  const auto parsed = dog::engine::ParseModelDescription(props);
  if (!parsed.ok()) {
    Require(parsed.status().code() == absl::StatusCode::kInvalidArgument, "INVALID_ARGUMENT");
    Require(parsed.status().message().find("model metadata") != std::string_view::npos,
            "error names the metadata");
    return 0;
  }
  const dog::engine::ModelDescription& d = *parsed;
  Require(d.rows >= 1 && d.cols >= 1 && d.stride >= 1, "positive sizes");
  Require(d.padded_rows() >= d.rows && d.padded_rows() % d.stride == 0, "padded rows");
  Require(d.padded_cols() >= d.cols && d.padded_cols() % d.stride == 0, "padded cols");
  Require(d.classes.size() >= 2, "two classes at least");
  Require(d.dynamic_class >= 0 && static_cast<std::size_t>(d.dynamic_class) < d.classes.size() &&
              d.classes[d.dynamic_class] == "dynamic",
          "dynamic class");
  Require(d.decision_threshold > 0.0f && d.decision_threshold <= 1.0f, "threshold in (0, 1]");
  Require(dog::CheckEncoding(d.encoding).ok(), "encoding is valid");
  for (const auto& [name, value] : d.metrics) Require(std::isfinite(value), "finite metric");

  // Round trip: what the tools write must parse back to the same description.
  const auto again = dog::engine::ParseModelDescription(dog::engine::ToMetadataProps(d));
  Require(again.ok(), "ToMetadataProps output parses");
  Require(again->architecture == d.architecture && again->rows == d.rows && again->cols == d.cols &&
              again->stride == d.stride && again->classes == d.classes &&
              again->dynamic_class == d.dynamic_class &&
              again->orientation_heads == d.orientation_heads &&
              again->encoding.combination == d.encoding.combination &&
              again->encoding.discretize_8bit == d.encoding.discretize_8bit &&
              again->training_data == d.training_data && again->extra == d.extra,
          "round trip keeps the exact fields");
  Require(Near(again->encoding.range_t, d.encoding.range_t) &&
              Near(again->decision_threshold, d.decision_threshold),
          "round trip keeps the numbers");
  Require(again->metrics.size() == d.metrics.size(), "round trip keeps the metrics");
  for (const auto& [name, value] : d.metrics) {
    const auto it = again->metrics.find(name);
    Require(it != again->metrics.end() && Near(it->second, value), "round trip keeps a metric");
  }
  return 0;
}
