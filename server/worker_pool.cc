#include "server/worker_pool.h"

#include <utility>

namespace dog::server {

WorkerPool::WorkerPool(int workers, std::size_t capacity, DepthObserver observer,
                       std::chrono::microseconds max_wait)
    : capacity_(capacity < 1 ? 1 : capacity), max_wait_(max_wait), observer_(std::move(observer)) {
  const int n = workers < 1 ? 1 : workers;
  threads_.reserve(n);
  for (int i = 0; i < n; ++i) threads_.emplace_back([this] { WorkerLoop(); });
}

WorkerPool::~WorkerPool() { Shutdown(); }

bool WorkerPool::TrySubmit(Task task, Refusal* refusal) {
  const auto now = std::chrono::steady_clock::now();
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_ || queue_.size() >= capacity_) return false;
    if (max_wait_.count() > 0 && !queue_.empty() && now - queue_.front().enqueued > max_wait_) {
      if (refusal != nullptr) {
        refusal->backlogged = true;
        refusal->oldest_wait_ms =
            std::chrono::duration<double, std::milli>(now - queue_.front().enqueued).count();
      }
      return false;
    }
    queue_.push_back(Entry{std::move(task), now});
    if (observer_) observer_(queue_.size());
  }
  cv_.notify_one();
  return true;
}

void WorkerPool::Submit(Task task) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!stopping_) {
      queue_.push_back(Entry{std::move(task), std::chrono::steady_clock::now()});
      if (observer_) observer_(queue_.size());
      task = nullptr;
    }
  }
  if (task) {
    std::move(task)();
    return;
  }
  cv_.notify_one();
}

std::size_t WorkerPool::depth() const {
  std::lock_guard<std::mutex> lock(mu_);
  return queue_.size();
}

void WorkerPool::Shutdown() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  for (std::thread& t : threads_) {
    if (t.joinable()) t.join();
  }
  threads_.clear();
}

void WorkerPool::WorkerLoop() {
  for (;;) {
    Task task;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping and drained
      task = std::move(queue_.front().task);
      queue_.pop_front();
      if (observer_) observer_(queue_.size());
    }
    std::move(task)();
  }
}

}  // namespace dog::server
