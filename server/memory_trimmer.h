// Returns freed heap memory to the operating system while the server is idle. glibc keeps the
// memory of freed request buffers in its arenas, so after a burst (a full queue of large frames)
// the resident set stayed at its peak for good; malloc_trim(0) releases the free pages. A thread
// wakes every `period` and trims when `idle()` says no work is queued; on other C libraries it
// does nothing. Thread-safe; the destructor stops the thread.
#ifndef DOG_SERVER_MEMORY_TRIMMER_H_
#define DOG_SERVER_MEMORY_TRIMMER_H_

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>

namespace dog::server {

// Makes glibc keep memory freed between frames for reuse: a fixed mmap threshold of 32 MiB (the
// largest glibc allows) and a trim threshold of 128 MiB instead of the adaptive defaults. With
// the defaults, the planes of a 600 x 600 frame (seven 1.4 MB buffers, 10 MB as float32) were
// returned to the kernel after every frame and faulted in — and zeroed by the kernel — again by
// the next one: 2 500 page faults and about 3.5 ms per frame in the wire decoder alone. The
// MemoryTrimmer still hands the memory back once the server is idle. Process-wide, so only the
// dogserve binary (and benchmarks) call it, once at start-up before any threads; it leaves the
// allocator alone when GLIBC_TUNABLES sets glibc.malloc.* (the operator's choice wins). Returns
// whether the thresholds were set (false on other C libraries).
bool KeepFreedFrameMemory();

class MemoryTrimmer {
 public:
  MemoryTrimmer(std::chrono::milliseconds period, std::function<bool()> idle);
  ~MemoryTrimmer();

  MemoryTrimmer(const MemoryTrimmer&) = delete;
  MemoryTrimmer& operator=(const MemoryTrimmer&) = delete;

  int trims() const;  // how many times memory was trimmed (tests)

 private:
  void Loop();

  const std::chrono::milliseconds period_;
  const std::function<bool()> idle_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  bool stopping_ = false;
  int trims_ = 0;
  std::thread thread_;
};

}  // namespace dog::server

#endif  // DOG_SERVER_MEMORY_TRIMMER_H_
