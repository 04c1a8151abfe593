#include "server/memory_trimmer.h"

#include <utility>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace dog::server {

MemoryTrimmer::MemoryTrimmer(std::chrono::milliseconds period, std::function<bool()> idle)
    : period_(period), idle_(std::move(idle)), thread_([this] { Loop(); }) {}

MemoryTrimmer::~MemoryTrimmer() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

int MemoryTrimmer::trims() const {
  std::lock_guard<std::mutex> lock(mu_);
  return trims_;
}

void MemoryTrimmer::Loop() {
  std::unique_lock<std::mutex> lock(mu_);
  while (!cv_.wait_for(lock, period_, [this] { return stopping_; })) {
    if (!idle_()) continue;
#if defined(__GLIBC__)
    lock.unlock();
    malloc_trim(0);
    lock.lock();
    ++trims_;
#endif
  }
}

}  // namespace dog::server
