// A fixed set of worker threads fed by one bounded FIFO queue. Heavy per-frame work runs here,
// never on gRPC's callback threads. The queue is bounded in count (`capacity`) and, optionally,
// in time: with `max_wait` > 0 a new task is refused while the oldest queued task has waited
// longer than `max_wait` (a standing backlog: the newcomer would wait longer still). Thread-safe.
#ifndef DOG_SERVER_WORKER_POOL_H_
#define DOG_SERVER_WORKER_POOL_H_

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "absl/functional/any_invocable.h"

namespace dog::server {

class WorkerPool {
 public:
  using Task = absl::AnyInvocable<void() &&>;
  // Called with the new queue depth whenever it changes (under the pool's lock: keep it cheap).
  using DepthObserver = std::function<void(std::size_t depth)>;

  // workers >= 1, capacity >= 1 (tasks waiting, not counting those running); max_wait 0: no
  // time bound.
  WorkerPool(int workers, std::size_t capacity, DepthObserver observer = nullptr,
             std::chrono::microseconds max_wait = std::chrono::microseconds(0));
  ~WorkerPool();  // Shutdown()

  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  // Why TrySubmit refused a task (for the caller's message).
  struct Refusal {
    bool backlogged = false;    // the oldest task had waited longer than max_wait
    double oldest_wait_ms = 0;  // how long it had waited
  };
  // Queues `task`. False (task dropped, not run) when the queue holds `capacity` tasks, when the
  // oldest queued task has waited longer than max_wait, or when the pool is shut down; the
  // caller answers UNAVAILABLE (`refusal`, when given, says which).
  bool TrySubmit(Task task, Refusal* refusal = nullptr);

  // Queues `task` regardless of capacity (continuations of work already admitted, e.g. the
  // post-processing of a computed batch). After Shutdown() began, runs `task` on the caller.
  void Submit(Task task);

  std::size_t depth() const;
  std::size_t capacity() const { return capacity_; }
  std::chrono::microseconds max_wait() const { return max_wait_; }

  // Stops accepting, runs every task already queued, joins the workers. Idempotent.
  void Shutdown();

 private:
  void WorkerLoop();

  struct Entry {
    Task task;
    std::chrono::steady_clock::time_point enqueued;
  };

  const std::size_t capacity_;
  const std::chrono::microseconds max_wait_;
  DepthObserver observer_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Entry> queue_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace dog::server

#endif  // DOG_SERVER_WORKER_POOL_H_
