// A small fixed-size thread pool for data-parallel loops. ParallelFor splits [0, n) into
// `tasks` contiguous chunks (the chunking depends only on n and tasks, never on the number of
// threads, so reductions that combine per-chunk results in chunk order are reproducible) and
// blocks until every chunk has run. The calling thread takes part. One ParallelFor at a time per
// pool (calls from several threads are serialised by a mutex); `fn` must not call back into the
// same pool.
#ifndef DOG_SIM_COMMON_THREAD_POOL_H_
#define DOG_SIM_COMMON_THREAD_POOL_H_

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace dog::sim {

class ThreadPool {
 public:
  // `threads` total workers including the caller; <= 0 means std::thread::hardware_concurrency.
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }

  // Calls fn(task, begin, end) for task in [0, tasks), where [begin, end) is the task's chunk of
  // [0, n). Chunks are as equal as possible; empty chunks are still called (begin == end).
  void ParallelFor(int64_t n, int tasks,
                   const std::function<void(int task, int64_t begin, int64_t end)>& fn);

  // Chunk bounds used by ParallelFor.
  static int64_t ChunkBegin(int64_t n, int tasks, int task) {
    return n * static_cast<int64_t>(task) / tasks;
  }

 private:
  void WorkerLoop();
  void RunTasks();

  std::vector<std::thread> workers_;
  std::mutex call_mutex_;  // serialises ParallelFor calls
  std::mutex mutex_;
  std::condition_variable start_cv_;
  std::condition_variable done_cv_;
  // Current job, guarded by mutex_ (next_task_ is claimed under the mutex too; tasks are coarse).
  const std::function<void(int, int64_t, int64_t)>* fn_ = nullptr;
  int64_t n_ = 0;
  int tasks_ = 0;
  int next_task_ = 0;
  int pending_ = 0;
  uint64_t generation_ = 0;
  bool stop_ = false;
};

}  // namespace dog::sim

#endif  // DOG_SIM_COMMON_THREAD_POOL_H_
