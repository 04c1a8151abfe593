// One Stream call (bidirectional, callback API). Contract:
//   - every StreamRequest gets exactly one StreamResponse with the request's sequence number and
//     its own FrameStatus; responses are written in request order;
//   - a bad frame is answered in band (FrameStatus with the gRPC code and message) and the stream
//     goes on; frames are computed on the worker pool, a full queue is answered in band with
//     UNAVAILABLE;
//   - at most `stream_window` frames are in flight; reading pauses while the window is full
//     (flow control back to the client);
//   - latest_wins: a newer frame supersedes frames of this stream still waiting — in the worker
//     queue or in a model's batching queue — before compute (answered ABORTED "superseded",
//     counted in dog_stream_stale_frames_dropped_total);
//   - the call finishes OK after the client half-closes and every response is written, CANCELLED
//     when the client cancels (no further work is started).
// Owns itself: created by InferenceService::Stream, deleted in OnDone (gRPC's contract).
#ifndef DOG_SERVER_STREAM_REACTOR_H_
#define DOG_SERVER_STREAM_REACTOR_H_

#include <atomic>
#include <deque>
#include <memory>
#include <mutex>

#include "dog/v1/inference.grpc.pb.h"
#include "server/inference_service.h"
#include "server/stage_clock.h"

namespace dog::server {

class StreamReactor final : public grpc::ServerBidiReactor<v1::StreamRequest, v1::StreamResponse> {
 public:
  // A non-OK `admission` (auth) finishes the call with it before reading anything.
  StreamReactor(grpc::CallbackServerContext* context, const ServiceDeps& deps,
                const absl::Status& admission);

  void OnReadDone(bool ok) override;
  void OnWriteDone(bool ok) override;
  void OnCancel() override;
  void OnDone() override;

 private:
  enum class SlotState { kQueued, kRunning, kSuperseded };
  struct Slot {
    v1::StreamRequest request;
    v1::StreamResponse response;
    SteadyTime received;
    std::atomic<SlotState> state{SlotState::kQueued};
    // Set by a newer latest_wins frame while this one runs; its model queue drops it unless the
    // device already has it.
    std::atomic<bool> stale{false};
    bool ready = false;  // response filled (guarded by mu_)
  };
  // What to do after releasing mu_ (gRPC operations are started outside the lock).
  struct Actions {
    v1::StreamResponse* write = nullptr;
    bool read = false;
    bool finish = false;
    grpc::Status finish_status;
  };

  ~StreamReactor() override = default;

  void Compute(Slot* slot);
  void Complete(Slot* slot, const absl::Status& status);
  // Decides the next write / read / finish; call with mu_ held.
  Actions NextActionsLocked();
  void Perform(const Actions& actions);

  grpc::CallbackServerContext* const context_;
  const ServiceDeps deps_;
  v1::StreamRequest incoming_;  // buffer of the outstanding read

  std::mutex mu_;
  // Request order; front is written next. Shared with the slot's queued Compute task: a
  // superseded slot is answered and may be written and popped while that task still waits in
  // the worker queue (with a unique_ptr the task then read freed memory — a crash found by
  // scripts/soak.py with latest_wins streams).
  std::deque<std::shared_ptr<Slot>> pending_;
  int running_ = 0;  // pool tasks that still reference this
  bool read_outstanding_ = false;
  bool reads_done_ = false;
  bool write_outstanding_ = false;
  bool cancelled_ = false;
  bool finished_ = false;
};

}  // namespace dog::server

#endif  // DOG_SERVER_STREAM_REACTOR_H_
