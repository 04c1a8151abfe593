#include "sim/common/thread_pool.h"

#include <algorithm>

namespace dog::sim {

ThreadPool::ThreadPool(int threads) {
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  workers_.reserve(threads - 1);
  for (int i = 1; i < threads; ++i) workers_.emplace_back([this] { WorkerLoop(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  start_cv_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void ThreadPool::RunTasks() {
  // Claims tasks one at a time until none is left; called with mutex_ not held.
  while (true) {
    int task;
    const std::function<void(int, int64_t, int64_t)>* fn;
    int64_t n;
    int tasks;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (fn_ == nullptr || next_task_ >= tasks_) return;
      task = next_task_++;
      fn = fn_;
      n = n_;
      tasks = tasks_;
    }
    (*fn)(task, ChunkBegin(n, tasks, task), ChunkBegin(n, tasks, task + 1));
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (--pending_ == 0) done_cv_.notify_all();
    }
  }
}

void ThreadPool::WorkerLoop() {
  uint64_t seen = 0;
  while (true) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      start_cv_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
    }
    RunTasks();
  }
}

void ThreadPool::ParallelFor(int64_t n, int tasks,
                             const std::function<void(int, int64_t, int64_t)>& fn) {
  if (tasks <= 0) return;
  std::lock_guard<std::mutex> call_lock(call_mutex_);
  if (workers_.empty() || tasks == 1) {
    for (int t = 0; t < tasks; ++t) fn(t, ChunkBegin(n, tasks, t), ChunkBegin(n, tasks, t + 1));
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    fn_ = &fn;
    n_ = n;
    tasks_ = tasks;
    next_task_ = 0;
    pending_ = tasks;
    ++generation_;
  }
  start_cv_.notify_all();
  RunTasks();
  std::unique_lock<std::mutex> lock(mutex_);
  done_cv_.wait(lock, [&] { return pending_ == 0; });
  fn_ = nullptr;
}

}  // namespace dog::sim
