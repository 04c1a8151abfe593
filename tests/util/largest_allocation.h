// Records the largest single heap allocation of the test executable that links it: its object
// file replaces the global operator new/delete (so link it into its own test binary only). Used
// to assert that a parser rejects an inflated declared size before allocating it. Thread-safe.
#ifndef DOG_TESTS_UTIL_LARGEST_ALLOCATION_H_
#define DOG_TESTS_UTIL_LARGEST_ALLOCATION_H_

#include <cstddef>

namespace dog::testing {

// Forgets the allocations so far.
void ResetLargestAllocation();
// The largest size passed to operator new (or new[]) since the last reset, in bytes.
std::size_t LargestAllocation();

}  // namespace dog::testing

#endif  // DOG_TESTS_UTIL_LARGEST_ALLOCATION_H_
