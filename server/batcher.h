// Per-model dynamic batcher (DESIGN §6): a bounded queue of decoded frames in front of a fixed
// set of engine sessions, one thread per session. A session thread takes the oldest frame and
// waits until `max_batch` frames with the same frame options are queued or the oldest has waited
// `max_queue_delay_us`, then runs them as one engine call (Session::RunFrames). Frames with other
// options (thresholds) stay queued for a later batch, in order. Unless `wait_when_idle`, an idle
// model does not wait for its batch to fill: when no frame of the model is in flight on any
// device and none is expected (Expect(): a request resolved to the model and still being
// decoded), the oldest frame's batch leaves at once, so a lone caller pays no
// max_queue_delay_us.
//
// Devices: the sessions are grouped by the device they run on (a model placed on several GPUs).
// The queue is shared, and a ready batch goes to the device with the fewest frames in flight
// (taken and not yet answered) among the devices with an idle session; ties go to the device
// that took a batch least recently, so an idle model's frames rotate over its devices. A device
// thus holds at most sessions x max_batch frames, and a slower device takes fewer batches.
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
#include <string>
#include <thread>
#include <vector>

#include "absl/functional/any_invocable.h"
#include "absl/functional/function_ref.h"
#include "absl/status/status.h"
#include "core/engine/backend.h"
#include "core/grid/grid.h"
#include "server/expected_frame.h"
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
  // Frames batch together only when their thresholds are equal; a batch decodes the angles when
  // any of its frames has want_orientation.
  engine::FrameOptions options;
  std::chrono::system_clock::time_point deadline = std::chrono::system_clock::time_point::max();
  std::function<bool()> is_cancelled;   // thread-safe; null = never cancelled
  std::function<bool()> is_superseded;  // thread-safe; null = never (stream latest_wins)
  // Called exactly once, on a session thread (or in Submit()/Shutdown() for refusals):
  // the engine's result for this frame, or why there is none.
  absl::AnyInvocable<void(absl::Status, engine::FrameResult, BatchTiming) &&> done;
  ExpectedFrame expected;  // this frame's announcement (Expect()), if any; Submit() releases it
  SteadyTime enqueued;     // set by Submit()
};

// Counts what happened to frames (metrics); every method is called on a session thread, without
// the batcher's lock unless noted, and must be thread-safe. `device` is a DeviceSessions label.
class BatchObserver {
 public:
  virtual ~BatchObserver() = default;
  virtual void OnQueueDepth(std::size_t depth) = 0;  // also under the lock: keep cheap
  // Frames taken by `device` and not yet answered; under the lock: keep cheap.
  virtual void OnDeviceInFlight(const std::string& device, int frames) = 0;
  virtual void OnBatch(const std::string& device, int frames, double infer_us) = 0;  // one call
  virtual void OnDropped(bool deadline_exceeded) = 0;  // before device work
};

// The sessions of a model on one device.
struct DeviceSessions {
  std::string device;  // label for metrics, health and logs: "cpu", "cuda:0", "cuda:1", ...
  // The weights on this device that `sessions` run (declared first: it outlives them); null for
  // sessions that hold what they need.
  std::shared_ptr<const engine::Model> model;
  std::vector<std::unique_ptr<engine::Session>> sessions;
};

// What one device of a batcher has done so far.
struct DeviceLoad {
  std::string device;
  int sessions = 0;
  int in_flight = 0;   // frames taken and not yet answered
  int64_t frames = 0;  // frames taken since start (computed, or dropped before device work)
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
    // A lone frame of an idle model waits max_queue_delay_us too (Triton's rule); false: it
    // leaves at once (see the header comment).
    bool wait_when_idle = false;
  };

  // One thread per session; `devices` non-empty, each with at least one session; `observer` may
  // be null and must outlive the Batcher.
  Batcher(const Options& options, std::vector<DeviceSessions> devices, BatchObserver* observer);
  ~Batcher();  // Shutdown()

  Batcher(const Batcher&) = delete;
  Batcher& operator=(const Batcher&) = delete;

  // Queues `job`. When the queue holds queue_size frames, its oldest frame waited longer than
  // the wait bound, or the batcher is shutting down, calls job->done inline with UNAVAILABLE
  // ("server busy: the model queue is full ...", "... has waited ..." or "... being
  // unloaded ...") and returns that status.
  absl::Status Submit(std::unique_ptr<BatchJob> job);

  // Announces a frame that will be submitted (or abandoned) soon; until the returned object is
  // released, an idle model's queued frames wait for it up to max_queue_delay_us. Must be
  // released before the Batcher is destroyed.
  ExpectedFrame Expect();

  // Stops accepting, runs (or drops, when cancelled or expired) every queued frame, joins the
  // session threads. Idempotent. Must not be called from a callback.
  void Shutdown();

  std::size_t depth() const;
  std::vector<DeviceLoad> device_loads() const;
  const Options& options() const { return options_; }

 private:
  struct DeviceState {
    DeviceLoad load;
    int idle = 0;            // session threads waiting for a batch
    uint64_t last_take = 0;  // take_count_ when it last took a batch; 0: never
  };

  // True when a frame that has waited `waited_us` is beyond the wait bound (max-queue-wait-ms on
  // top of the batch fill delay); never without a bound.
  bool WaitedTooLong(double waited_us) const;
  void EndExpectation();
  void SessionLoop(std::size_t device, engine::Session* session);
  // With mu_ held: the device that should take the next batch (see the header comment).
  std::size_t PreferredDeviceLocked() const;
  // With mu_ held: the frames of the next batch, or empty when the caller should wait until
  // `*wake` (a fill deadline) or a notification.
  std::vector<std::unique_ptr<BatchJob>> TakeBatchLocked(SteadyTime now, SteadyTime* wake);
  // Drops or runs `batch`, calls `release` once (after the engine call, or when nothing is
  // left to run), then answers the frames.
  void RunBatch(const std::string& device, engine::Session* session,
                std::vector<std::unique_ptr<BatchJob>> batch, absl::FunctionRef<void()> release);

  const Options options_;
  BatchObserver* const observer_;
  std::vector<DeviceSessions> sessions_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::unique_ptr<BatchJob>> queue_;
  std::vector<DeviceState> devices_;  // parallel to sessions_
  uint64_t take_count_ = 0;
  int expected_ = 0;  // announced frames not yet submitted or abandoned
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace dog::server

#endif  // DOG_SERVER_BATCHER_H_
