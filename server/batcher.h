// Per-model dynamic batcher (DESIGN §6): a bounded queue of decoded frames in front of a fixed
// set of engine sessions, one thread per session. A session thread takes the oldest frame and
// waits until `max_batch` frames with the same frame options are queued or the oldest has waited
// `max_queue_delay_us`, then runs them as one engine call (Session::RunFrames). Frames with other
// options (thresholds) stay queued for a later batch, in order.
//
// Before any device work every frame of a batch is checked: a passed deadline is answered
// DEADLINE_EXCEEDED, a cancelled call CANCELLED and a superseded stream frame ABORTED; none of
// them reaches the engine (expiries are counted by the observer). Thread-safety: Submit() and
// Shutdown() may be called from any thread; callbacks run on the session threads and must be cheap
// (hand heavy work to another executor) and must not destroy the Batcher.
#ifndef DOG_SERVER_BATCHER_H_
#define DOG_SERVER_BATCHER_H_

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "absl/functional/any_invocable.h"
#include "absl/status/status.h"
#include "core/engine/backend.h"
#include "core/grid/grid.h"
#include "server/stage_clock.h"

namespace dog::server {

// What a session thread measured for the batch a frame ran in.
struct BatchTiming {
  double queue_us = 0.0;  // Submit() to the start of the engine call (or the drop)
  double infer_us = 0.0;  // the engine call (shared by the whole batch)
  int batch_size = 0;     // 0 when the frame was dropped before device work
};

struct BatchJob {
  std::shared_ptr<const Grid> grid;  // validated, the model's rows x cols
  engine::FrameOptions options;      // frames batch together only when their options are equal
  std::chrono::system_clock::time_point deadline = std::chrono::system_clock::time_point::max();
  std::function<bool()> is_cancelled;   // thread-safe; null = never cancelled
  std::function<bool()> is_superseded;  // thread-safe; null = never (stream latest_wins)
  // Called exactly once, on a session thread (or in Submit()/Shutdown() for refusals):
  // the engine's result for this frame, or why there is none.
  absl::AnyInvocable<void(absl::Status, engine::FrameResult, BatchTiming) &&> done;
  SteadyTime enqueued;  // set by Submit()
};

// Counts what happened to frames (metrics); every method is called on a session thread, without
// the batcher's lock, and must be thread-safe.
class BatchObserver {
 public:
  virtual ~BatchObserver() = default;
  virtual void OnQueueDepth(std::size_t depth) = 0;       // also under the lock: keep cheap
  virtual void OnBatch(int frames, double infer_us) = 0;  // one engine call
  virtual void OnDropped(bool deadline_exceeded) = 0;     // before device work
};

class Batcher {
 public:
  struct Options {
    int max_batch = 4;
    int max_queue_delay_us = 1000;
    int queue_size = 64;
    // max-queue-wait-ms: longest wait of a frame beyond max_queue_delay_us; 0: no bound. A new
    // frame is refused while the oldest queued frame has waited longer, and a frame that waited
    // longer when its batch starts is answered UNAVAILABLE without device work.
    int max_queue_wait_us = 0;
  };

  // One thread per session; `observer` may be null and must outlive the Batcher.
  Batcher(const Options& options, std::vector<std::unique_ptr<engine::Session>> sessions,
          BatchObserver* observer);
  ~Batcher();  // Shutdown()

  Batcher(const Batcher&) = delete;
  Batcher& operator=(const Batcher&) = delete;

  // Queues `job`. When the queue holds queue_size frames, its oldest frame waited longer than
  // the wait bound, or the batcher is shutting down, calls job->done inline with UNAVAILABLE
  // ("server busy: the model queue is full ...", "... has waited ..." or "... being
  // unloaded ...") and returns that status.
  absl::Status Submit(std::unique_ptr<BatchJob> job);

  // Stops accepting, runs (or drops, when cancelled or expired) every queued frame, joins the
  // session threads. Idempotent. Must not be called from a callback.
  void Shutdown();

  std::size_t depth() const;
  const Options& options() const { return options_; }

 private:
  void SessionLoop(engine::Session* session);
  // With mu_ held: the frames of the next batch, or empty when the caller should wait until
  // `*wake` (a fill deadline) or a notification.
  std::vector<std::unique_ptr<BatchJob>> TakeBatchLocked(SteadyTime now, SteadyTime* wake);
  void RunBatch(engine::Session* session, std::vector<std::unique_ptr<BatchJob>> batch);

  const Options options_;
  BatchObserver* const observer_;
  std::vector<std::unique_ptr<engine::Session>> sessions_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::unique_ptr<BatchJob>> queue_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace dog::server

#endif  // DOG_SERVER_BATCHER_H_
