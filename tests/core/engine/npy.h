// Minimal reader for the little-endian float32 C-order .npy files the fixture script writes.
#ifndef DOG_TESTS_CORE_ENGINE_NPY_H_
#define DOG_TESTS_CORE_ENGINE_NPY_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace dog::engine::testing {

struct NpyArray {
  std::vector<int64_t> shape;
  std::vector<float> data;
};

absl::StatusOr<NpyArray> ReadNpy(const std::string& path);

// Absolute path of a file under tests/fixtures/models (tests run from the source root).
std::string FixturePath(const std::string& relative);

}  // namespace dog::engine::testing

#endif  // DOG_TESTS_CORE_ENGINE_NPY_H_
