#include "server/batcher.h"

#include <span>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace dog::server {
namespace {

// Frames that may share a batch: the same thresholds. Whether a frame wants the orientation
// plane does not split batches (Segment and Orient frames batch together); the batch decodes it
// when any of its frames wants it (RunBatch).
bool SameOptions(const engine::FrameOptions& a, const engine::FrameOptions& b) {
  return a.occupancy_threshold == b.occupancy_threshold &&
         a.decision_threshold == b.decision_threshold;
}

}  // namespace

Batcher::Batcher(const Options& options, std::vector<DeviceSessions> devices,
                 BatchObserver* observer)
    : options_(options), observer_(observer), sessions_(std::move(devices)) {
  devices_.resize(sessions_.size());
  for (std::size_t d = 0; d < sessions_.size(); ++d) {
    devices_[d].load.device = sessions_[d].device;
    devices_[d].load.sessions = static_cast<int>(sessions_[d].sessions.size());
    devices_[d].idle = devices_[d].load.sessions;  // before the threads start: all take work
    if (observer_ != nullptr) observer_->OnDeviceInFlight(sessions_[d].device, 0);  // 0 series
  }
  for (std::size_t d = 0; d < sessions_.size(); ++d) {
    for (auto& session : sessions_[d].sessions) {
      threads_.emplace_back([this, d, s = session.get()] { SessionLoop(d, s); });
    }
  }
}

Batcher::~Batcher() { Shutdown(); }

ExpectedFrame Batcher::Expect() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    ++expected_;
  }
  return ExpectedFrame([this] { EndExpectation(); });
}

void Batcher::EndExpectation() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    --expected_;
  }
  cv_.notify_all();  // an idle model's lone frame may leave now
}

absl::Status Batcher::Submit(std::unique_ptr<BatchJob> job) {
  // Released after the frame is queued (or refused): a session thread that looks in between
  // sees this frame and its announcement, and waits for the release's notification.
  ExpectedFrame expected = std::move(job->expected);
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
    } else if (WaitedTooLong(oldest_us)) {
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
  expected.Release();
  if (!refused.ok()) {
    std::move(job->done)(refused, engine::FrameResult{}, BatchTiming{});
    return refused;
  }
  cv_.notify_all();  // session threads waiting for a batch to fill re-check the count
  return absl::OkStatus();
}

bool Batcher::WaitedTooLong(double waited_us) const {
  return options_.max_queue_wait_us > 0 &&
         waited_us > options_.max_queue_wait_us + options_.max_queue_delay_us;
}

std::size_t Batcher::depth() const {
  std::lock_guard<std::mutex> lock(mu_);
  return queue_.size();
}

std::vector<DeviceLoad> Batcher::device_loads() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<DeviceLoad> out;
  out.reserve(devices_.size());
  for (const DeviceState& d : devices_) out.push_back(d.load);
  return out;
}

std::size_t Batcher::PreferredDeviceLocked() const {
  std::size_t best = devices_.size();
  for (std::size_t d = 0; d < devices_.size(); ++d) {
    const DeviceState& s = devices_[d];
    if (s.idle == 0) continue;
    if (best == devices_.size() || s.load.in_flight < devices_[best].load.in_flight ||
        (s.load.in_flight == devices_[best].load.in_flight &&
         s.last_take < devices_[best].last_take)) {
      best = d;
    }
  }
  return best;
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
  bool model_busy = options_.wait_when_idle || expected_ > 0;
  for (const DeviceState& d : devices_) model_busy = model_busy || d.load.in_flight > 0;
  if (matching < options_.max_batch && now < fill_deadline && model_busy && !stopping_) {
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

void Batcher::SessionLoop(std::size_t device, engine::Session* session) {
  DeviceState& state = devices_[device];  // counted idle from the constructor on
  for (;;) {
    std::vector<std::unique_ptr<BatchJob>> batch;
    {
      std::unique_lock<std::mutex> lock(mu_);
      for (;;) {
        if (queue_.empty()) {
          if (stopping_) {
            --state.idle;
            return;
          }
          cv_.wait(lock);
          continue;
        }
        // Another device is less loaded and has an idle session: it takes this batch (it is
        // woken by the same notifications, and waits on the fill deadline itself). Draining
        // at shutdown takes whatever session is free.
        if (!stopping_ && PreferredDeviceLocked() != device) {
          cv_.wait(lock);
          continue;
        }
        SteadyTime wake{};
        batch = TakeBatchLocked(std::chrono::steady_clock::now(), &wake);
        if (!batch.empty()) break;
        cv_.wait_until(lock, wake);
      }
      --state.idle;
      state.load.in_flight += static_cast<int>(batch.size());
      state.load.frames += static_cast<int64_t>(batch.size());
      state.last_take = ++take_count_;
      if (observer_ != nullptr)
        observer_->OnDeviceInFlight(state.load.device, state.load.in_flight);
    }
    // The queue and the devices' loads changed: another session may now have a full batch, or
    // be the preferred one.
    cv_.notify_all();
    const int taken = static_cast<int>(batch.size());
    // The device is free again before the frames are answered, so that a caller who sends its
    // next frame on the answer finds this device idle and unloaded.
    RunBatch(sessions_[device].device, session, std::move(batch), [this, &state, taken] {
      {
        std::lock_guard<std::mutex> lock(mu_);
        state.load.in_flight -= taken;
        ++state.idle;
        if (observer_ != nullptr) {
          observer_->OnDeviceInFlight(state.load.device, state.load.in_flight);
        }
      }
      cv_.notify_all();
    });
  }
}

void Batcher::RunBatch(const std::string& device, engine::Session* session,
                       std::vector<std::unique_ptr<BatchJob>> batch,
                       absl::FunctionRef<void()> release) {
  const SteadyTime start = std::chrono::steady_clock::now();
  const auto wall_now = std::chrono::system_clock::now();
  std::vector<std::unique_ptr<BatchJob>> live;
  live.reserve(batch.size());
  for (auto& job : batch) {
    BatchTiming timing;
    timing.queue_us = MicrosBetween(job->enqueued, start);
    const bool waited_too_long = WaitedTooLong(timing.queue_us);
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
  if (live.empty()) {
    release();
    return;
  }
  std::vector<const Grid*> grids;
  grids.reserve(live.size());
  engine::FrameOptions batch_options = live.front()->options;
  for (const auto& job : live) {
    grids.push_back(job->grid.get());
    batch_options.want_orientation |= job->options.want_orientation;
    batch_options.want_probability |= job->options.want_probability;
    batch_options.want_probability_uint8 |= job->options.want_probability_uint8;
  }
  std::vector<engine::FrameResult> results;
  const SteadyTime infer_start = std::chrono::steady_clock::now();
  const absl::Status status =
      session->RunFrames(std::span<const Grid* const>(grids), batch_options, results);
  const double infer_us = MicrosBetween(infer_start, std::chrono::steady_clock::now());
  release();
  if (observer_ != nullptr) observer_->OnBatch(device, static_cast<int>(live.size()), infer_us);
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
