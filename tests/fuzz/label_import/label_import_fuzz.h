// Shared body of the label import fuzz targets: parse the bytes as one annotation format and
// check the invariants every successful parse must keep.
#ifndef DOG_TESTS_FUZZ_LABEL_IMPORT_LABEL_IMPORT_FUZZ_H_
#define DOG_TESTS_FUZZ_LABEL_IMPORT_LABEL_IMPORT_FUZZ_H_

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "client/dogctl/label_import.h"

namespace dog::fuzz {

// Every region the parsers accept is a polygon of at least 3 points with a heading, if any, in
// (-180, 180]; anything else would reach label_truth.h unchecked.
inline void CheckParsed(const dogctl::AnnotationSet& set) {
  for (const auto& frame : set.frames) {
    for (const auto& region : frame.regions) {
      if (region.polygon.size() < 3) std::abort();
      if (region.heading_deg && (*region.heading_deg <= -180 || *region.heading_deg > 180)) {
        std::abort();
      }
    }
  }
}

inline void FuzzParseAnnotations(const uint8_t* data, size_t size,
                                 dogctl::AnnotationFormat format) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  for (const auto source : {dogctl::LabelStudioSource::kAnnotations,
                            dogctl::LabelStudioSource::kAnnotationsOrPredictions}) {
    const auto parsed = dogctl::ParseAnnotations(text, format, source);
    // An error must say what is wrong; an empty message is a bug.
    if (!parsed.ok() && parsed.status().message().empty()) std::abort();
    if (parsed.ok()) CheckParsed(*parsed);
    if (format != dogctl::AnnotationFormat::kLabelStudio) break;  // source only matters there
  }
}

}  // namespace dog::fuzz

#endif  // DOG_TESTS_FUZZ_LABEL_IMPORT_LABEL_IMPORT_FUZZ_H_
