// A fixed set of worker threads fed by one bounded FIFO queue. Heavy per-frame work runs here,
// never on gRPC's callback threads. Thread-safe.
#ifndef DOG_SERVER_WORKER_POOL_H_
#define DOG_SERVER_WORKER_POOL_H_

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

  // workers >= 1, capacity >= 1 (tasks waiting, not counting those running).
  WorkerPool(int workers, std::size_t capacity, DepthObserver observer = nullptr);
  ~WorkerPool();  // Shutdown()

  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  // Queues `task`. False (task dropped, not run) when the queue holds `capacity` tasks or the
  // pool is shut down; the caller answers UNAVAILABLE.
  bool TrySubmit(Task task);

  // Queues `task` regardless of capacity (continuations of work already admitted, e.g. the
  // post-processing of a computed batch). After Shutdown() began, runs `task` on the caller.
  void Submit(Task task);

  std::size_t depth() const;
  std::size_t capacity() const { return capacity_; }

  // Stops accepting, runs every task already queued, joins the workers. Idempotent.
  void Shutdown();

 private:
  void WorkerLoop();

  const std::size_t capacity_;
  DepthObserver observer_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Task> queue_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace dog::server

#endif  // DOG_SERVER_WORKER_POOL_H_
