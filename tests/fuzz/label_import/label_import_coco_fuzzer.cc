// Fuzz target: bytes -> ParseAnnotations(AnnotationFormat::kCoco).
#include <cstddef>
#include <cstdint>

#include "tests/fuzz/label_import/label_import_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  dog::fuzz::FuzzParseAnnotations(data, size, dog::dogctl::AnnotationFormat::kCoco);
  return 0;
}
