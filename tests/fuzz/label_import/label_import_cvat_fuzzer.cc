// Fuzz target: bytes -> ParseAnnotations(AnnotationFormat::kCvat).
#include <cstddef>
#include <cstdint>

#include "tests/fuzz/label_import/label_import_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  dog::fuzz::FuzzParseAnnotations(data, size, dog::dogctl::AnnotationFormat::kCvat);
  return 0;
}
