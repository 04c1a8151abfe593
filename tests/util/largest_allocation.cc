#include "tests/util/largest_allocation.h"

#include <atomic>
#include <cstdlib>
#include <new>

namespace {
std::atomic<std::size_t> largest_request{0};
}  // namespace

void* operator new(std::size_t size) {
  std::size_t seen = largest_request.load(std::memory_order_relaxed);
  while (size > seen && !largest_request.compare_exchange_weak(seen, size)) {
  }
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return ::operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

// Under AddressSanitizer, libraries built without it (gRPC) may allocate through the sanitizer's
// operator new and free through this file's operator delete; the memory is malloc'ed either way,
// so the mismatch report is turned off for the binaries that link this probe (and only them).
#if defined(__SANITIZE_ADDRESS__)
extern "C" const char* __asan_default_options() { return "alloc_dealloc_mismatch=0"; }
#endif

namespace dog::testing {

void ResetLargestAllocation() { largest_request = 0; }
std::size_t LargestAllocation() { return largest_request.load(); }

}  // namespace dog::testing
