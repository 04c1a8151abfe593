// KeepFreedFrameMemory (server/memory_trimmer.h): after it, the memory of a freed frame is reused
// by the next one instead of being returned to the kernel and faulted in again. Its own test
// binary: the setting is process-wide.
#include <sys/resource.h>

#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

#include "gtest/gtest.h"
#include "server/memory_trimmer.h"

namespace dog::server {
namespace {

long MinorFaults() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_minflt;
}

// One 600 x 600 frame's float32 planes: seven 1.44 MB buffers, written in full and freed.
void DecodeOneFrame() {
  constexpr std::size_t kCells = 600 * 600;
  std::vector<std::unique_ptr<float[]>> planes;
  for (int c = 0; c < 7; ++c) {
    planes.push_back(std::make_unique_for_overwrite<float[]>(kCells));
    for (std::size_t i = 0; i < kCells; ++i) planes.back()[i] = static_cast<float>(i);
  }
}

TEST(KeepFreedFrameMemory, FramesAfterTheFirstCauseNoPageFaults) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "sanitizer allocators ignore mallopt";
#endif
#if !defined(__GLIBC__)
  GTEST_SKIP() << "glibc only";
#endif
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (tunables != nullptr && std::strstr(tunables, "glibc.malloc.") != nullptr) {
    EXPECT_FALSE(KeepFreedFrameMemory()) << "the operator's GLIBC_TUNABLES must win";
    GTEST_SKIP() << "GLIBC_TUNABLES sets the allocator";
  }
  ASSERT_TRUE(KeepFreedFrameMemory());
  DecodeOneFrame();  // the first frame faults its pages in
  const long before = MinorFaults();
  constexpr int kFrames = 20;
  for (int k = 0; k < kFrames; ++k) DecodeOneFrame();
  // 10 MB of fresh pages would be about 2 500 faults per frame.
  EXPECT_LT(MinorFaults() - before, 50) << "over " << kFrames << " frames";
}

}  // namespace
}  // namespace dog::server
