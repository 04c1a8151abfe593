#include "server/batcher.h"

#include <span>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace dog::server {
namespace {

bool SameOptions(const engine::FrameOptions& a, const engine::FrameOptions& b) {
  return a.occupancy_threshold == b.occupancy_threshold &&
         a.decision_threshold == b.decision_threshold && a.want_orientation == b.want_orientation;
}

}  // namespace

Batcher::Batcher(const Options& options, std::vector<std::unique_ptr<engine::Session>> sessions,
                 BatchObserver* observer)
    : options_(options), observer_(observer), sessions_(std::move(sessions)) {
  threads_.reserve(sessions_.size());
  for (auto& session : sessions_) {
    threads_.emplace_back([this, s = session.get()] { SessionLoop(s); });
  }
}

Batcher::~Batcher() { Shutdown(); }

absl::Status Batcher::Submit(std::unique_ptr<BatchJob> job) {
  absl::Status refused;
  const SteadyTime now = std::chrono::steady_clock::now();
  {
    std::lock_guard<std::mutex> lock(mu_);
    double oldest_us = 0.0;
    if (!queue_.empty()) oldest_us = MicrosBetween(queue_.front()->enqueued, now);
    if (stopping_) {
      refused = absl::UnavailableError("the model is being unloaded or the server is stopping");
    } else if (queue_.size() >= static_cast<std::size_t>(options_.queue_size)) {
      refused = absl::UnavailableError(
          absl::StrCat("server busy: the model queue is full (", options_.queue_size,
                       " frames waiting); retry after a short backoff"));
    } else if (options_.max_queue_wait_us > 0 &&
               oldest_us > options_.max_queue_wait_us + options_.max_queue_delay_us) {
      // A standing backlog: this frame would wait longer than the oldest one already has.
      refused = absl::UnavailableError(
          absl::StrFormat("server busy: the oldest frame in the model queue has waited %.1f ms "
                          "(max-queue-wait-ms %d); retry after a short backoff",
                          oldest_us / 1000.0, options_.max_queue_wait_us / 1000));
    } else {
      job->enqueued = now;
      queue_.push_back(std::move(job));
      if (observer_ != nullptr) observer_->OnQueueDepth(queue_.size());
    }
  }
  if (!refused.ok()) {
    std::move(job->done)(refused, engine::FrameResult{}, BatchTiming{});
    return refused;
  }
  cv_.notify_all();  // session threads waiting for a batch to fill re-check the count
  return absl::OkStatus();
}

std::size_t Batcher::depth() const {
  std::lock_guard<std::mutex> lock(mu_);
  return queue_.size();
}

void Batcher::Shutdown() {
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

std::vector<std::unique_ptr<BatchJob>> Batcher::TakeBatchLocked(SteadyTime now, SteadyTime* wake) {
  std::vector<std::unique_ptr<BatchJob>> batch;
  if (queue_.empty()) return batch;
  const BatchJob& first = *queue_.front();
  int matching = 0;
  for (const auto& job : queue_) {
    if (SameOptions(job->options, first.options)) ++matching;
    if (matching >= options_.max_batch) break;
  }
  const SteadyTime fill_deadline =
      first.enqueued + std::chrono::microseconds(options_.max_queue_delay_us);
  if (matching < options_.max_batch && now < fill_deadline && !stopping_) {
    *wake = fill_deadline;
    return batch;
  }
  const engine::FrameOptions key = first.options;
  for (auto it = queue_.begin();
       it != queue_.end() && batch.size() < static_cast<std::size_t>(options_.max_batch);) {
    if (SameOptions((*it)->options, key)) {
      batch.push_back(std::move(*it));
      it = queue_.erase(it);
    } else {
      ++it;
    }
  }
  if (observer_ != nullptr) observer_->OnQueueDepth(queue_.size());
  return batch;
}

void Batcher::SessionLoop(engine::Session* session) {
  for (;;) {
    std::vector<std::unique_ptr<BatchJob>> batch;
    {
      std::unique_lock<std::mutex> lock(mu_);
      for (;;) {
        if (queue_.empty()) {
          if (stopping_) return;
          cv_.wait(lock);
          continue;
        }
        SteadyTime wake{};
        batch = TakeBatchLocked(std::chrono::steady_clock::now(), &wake);
        if (!batch.empty()) break;
        cv_.wait_until(lock, wake);
      }
    }
    cv_.notify_all();  // the queue changed: another session may now have a full batch
    RunBatch(session, std::move(batch));
  }
}

void Batcher::RunBatch(engine::Session* session, std::vector<std::unique_ptr<BatchJob>> batch) {
  const SteadyTime start = std::chrono::steady_clock::now();
  const auto wall_now = std::chrono::system_clock::now();
  std::vector<std::unique_ptr<BatchJob>> live;
  live.reserve(batch.size());
  for (auto& job : batch) {
    BatchTiming timing;
    timing.queue_us = MicrosBetween(job->enqueued, start);
    const bool waited_too_long =
        options_.max_queue_wait_us > 0 &&
        timing.queue_us > options_.max_queue_wait_us + options_.max_queue_delay_us;
    if (waited_too_long && job->deadline > wall_now) {
      if (observer_ != nullptr) observer_->OnDropped(/*deadline_exceeded=*/false);
      std::move(job->done)(
          absl::UnavailableError(absl::StrFormat(
              "server busy: the frame waited %.1f ms in the model queue (max-queue-wait-ms %d); "
              "no device work was done; retry after a short backoff",
              timing.queue_us / 1000.0, options_.max_queue_wait_us / 1000)),
          engine::FrameResult{}, timing);
    } else if (job->deadline <= wall_now) {
      if (observer_ != nullptr) observer_->OnDropped(/*deadline_exceeded=*/true);
      std::move(job->done)(
          absl::DeadlineExceededError(
              absl::StrCat("the deadline passed while the frame waited ", timing.queue_us / 1000.0,
                           " ms in the model queue; no device work was done")),
          engine::FrameResult{}, timing);
    } else if (job->is_superseded && job->is_superseded()) {
      if (observer_ != nullptr) observer_->OnDropped(/*deadline_exceeded=*/false);
      std::move(job->done)(
          absl::AbortedError("superseded by a newer frame (latest_wins) before compute started"),
          engine::FrameResult{}, timing);
    } else if (job->is_cancelled && job->is_cancelled()) {
      if (observer_ != nullptr) observer_->OnDropped(/*deadline_exceeded=*/false);
      std::move(job->done)(absl::CancelledError("the call was cancelled before compute started"),
                           engine::FrameResult{}, timing);
    } else {
      live.push_back(std::move(job));
    }
  }
  if (live.empty()) return;
  std::vector<const Grid*> grids;
  grids.reserve(live.size());
  for (const auto& job : live) grids.push_back(job->grid.get());
  std::vector<engine::FrameResult> results;
  const SteadyTime infer_start = std::chrono::steady_clock::now();
  const absl::Status status =
      session->RunFrames(std::span<const Grid* const>(grids), live.front()->options, results);
  const double infer_us = MicrosBetween(infer_start, std::chrono::steady_clock::now());
  if (observer_ != nullptr) observer_->OnBatch(static_cast<int>(live.size()), infer_us);
  for (std::size_t i = 0; i < live.size(); ++i) {
    BatchTiming timing;
    timing.queue_us = MicrosBetween(live[i]->enqueued, infer_start);
    timing.infer_us = infer_us;
    timing.batch_size = static_cast<int>(live.size());
    if (!status.ok()) {
      std::move(live[i]->done)(absl::InternalError(absl::StrCat("engine: ", status.message())),
                               engine::FrameResult{}, timing);
    } else if (results.size() != live.size()) {
      std::move(live[i]->done)(
          absl::InternalError(absl::StrCat("engine returned ", results.size(), " results for ",
                                           live.size(), " frames")),
          engine::FrameResult{}, timing);
    } else {
      std::move(live[i]->done)(absl::OkStatus(), std::move(results[i]), timing);
    }
  }
}

}  // namespace dog::server
