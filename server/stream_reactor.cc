#include "server/stream_reactor.h"

#include <chrono>
#include <utility>

#include "absl/strings/str_cat.h"
#include "server/status_map.h"

namespace dog::server {

StreamReactor::StreamReactor(grpc::CallbackServerContext* context, const ServiceDeps& deps,
                             const absl::Status& admission)
    : context_(context), deps_(deps) {
  deps_.metrics->streams_active().Increment();
  if (!admission.ok()) {
    finished_ = true;
    Finish(ToGrpcStatus(admission));
    return;
  }
  read_outstanding_ = true;
  StartRead(&incoming_);
}

void StreamReactor::OnReadDone(bool ok) {
  Actions actions;
  std::shared_ptr<Slot> to_compute;
  {
    std::lock_guard<std::mutex> lock(mu_);
    read_outstanding_ = false;
    if (!ok || cancelled_) {
      reads_done_ = true;
    } else {
      auto slot = std::make_shared<Slot>();
      slot->request = std::move(incoming_);
      incoming_.Clear();
      slot->received = std::chrono::steady_clock::now();
      slot->response.set_sequence(slot->request.sequence());
      deps_.metrics->inflight().Increment();
      if (slot->request.latest_wins()) {
        for (auto& older : pending_) {
          SlotState expected = SlotState::kQueued;
          if (older->state.compare_exchange_strong(expected, SlotState::kSuperseded)) {
            ToFrameStatus(
                absl::AbortedError(absl::StrCat("superseded by frame ", slot->request.sequence(),
                                                " (latest_wins) before compute started")),
                older->response.mutable_status());
            older->ready = true;
            deps_.metrics->inflight().Decrement();
            const std::string model =
                deps_.handler->ModelLabel(older->request.task(), older->request.request());
            deps_.handler->CountUnhandled("Stream", absl::AbortedError(""),
                                          RejectReason::kSuperseded, model);
            deps_.metrics->CountStale(model);
          } else if (!older->ready) {
            older->stale = true;  // running: dropped if still in a model queue
          }
        }
      }
      to_compute = slot;
      pending_.push_back(std::move(slot));
      ++running_;
    }
    actions = NextActionsLocked();
  }
  // No Finish can be among `actions` while to_compute holds a reference (running_ > 0), so they
  // are started first; a Finish is always the last use of this object.
  Perform(actions);
  WorkerPool::Refusal refusal;
  if (to_compute != nullptr &&
      !deps_.pool->TrySubmit([this, to_compute] { Compute(to_compute.get()); }, &refusal)) {
    deps_.handler->CountUnhandled("Stream", absl::UnavailableError(""), RejectReason::kQueueFull);
    Complete(to_compute.get(), WorkerQueueRefusal(*deps_.pool, refusal));
  }
}

void StreamReactor::Compute(Slot* slot) {
  SlotState expected = SlotState::kQueued;
  if (!slot->state.compare_exchange_strong(expected, SlotState::kRunning)) {
    // Superseded: already answered; only release the reference.
    Actions actions;
    {
      std::lock_guard<std::mutex> lock(mu_);
      --running_;
      actions = NextActionsLocked();
    }
    Perform(actions);
    return;
  }
  const SteadyTime started = std::chrono::steady_clock::now();
  if (context_->IsCancelled()) {
    Complete(slot, absl::CancelledError("the stream was cancelled"));
    return;
  }
  if (const double waited = MicrosBetween(slot->received, started);
      deps_.max_queue_wait.count() > 0 && waited > deps_.max_queue_wait.count()) {
    deps_.handler->CountUnhandled(
        "Stream", absl::UnavailableError(""), RejectReason::kQueueFull,
        deps_.handler->ModelLabel(slot->request.task(), slot->request.request()));
    Complete(slot, WorkerWaitRefusal(*deps_.pool, waited));
    return;
  }
  CallInfo call;
  call.deadline = context_->deadline();
  call.is_cancelled = [context = context_] { return context->IsCancelled(); };
  call.is_superseded = [slot] { return slot->stale.load(); };
  deps_.handler->Start(slot->request.task(), "Stream", slot->request.request(), slot->received,
                       started, std::move(call), slot->response.mutable_response(),
                       [this, slot](FrameOutcome outcome) {
                         if (!outcome.status.ok()) slot->response.clear_response();
                         Complete(slot, outcome.status);
                       });
}

void StreamReactor::Complete(Slot* slot, const absl::Status& status) {
  ToFrameStatus(status, slot->response.mutable_status());
  slot->request.Clear();  // release the grid early
  deps_.metrics->inflight().Decrement();
  Actions actions;
  {
    std::lock_guard<std::mutex> lock(mu_);
    slot->ready = true;
    --running_;
    actions = NextActionsLocked();
  }
  Perform(actions);
}

StreamReactor::Actions StreamReactor::NextActionsLocked() {
  Actions actions;
  if (finished_) return actions;
  if (!cancelled_ && !write_outstanding_ && !pending_.empty() && pending_.front()->ready) {
    write_outstanding_ = true;
    actions.write = &pending_.front()->response;
  }
  if (!cancelled_ && !reads_done_ && !read_outstanding_ &&
      pending_.size() < static_cast<std::size_t>(deps_.stream_window)) {
    read_outstanding_ = true;
    actions.read = true;
  }
  const bool drained = reads_done_ && pending_.empty();
  if ((cancelled_ || drained) && running_ == 0 && !write_outstanding_ && !read_outstanding_) {
    finished_ = true;
    actions.finish = true;
    actions.finish_status = cancelled_
                                ? grpc::Status(grpc::StatusCode::CANCELLED, "stream cancelled")
                                : grpc::Status::OK;
  }
  return actions;
}

void StreamReactor::Perform(const Actions& actions) {
  // Finish is decided only when no write or read is outstanding, so it never races them; after
  // Finish this object may be deleted at any time, so it is the last thing done.
  if (actions.write != nullptr) StartWrite(actions.write);
  if (actions.read) StartRead(&incoming_);
  if (actions.finish) Finish(actions.finish_status);
}

void StreamReactor::OnWriteDone(bool ok) {
  Actions actions;
  {
    std::lock_guard<std::mutex> lock(mu_);
    write_outstanding_ = false;
    pending_.pop_front();
    if (!ok) cancelled_ = true;  // the client is gone
    actions = NextActionsLocked();
  }
  Perform(actions);
}

void StreamReactor::OnCancel() {
  Actions actions;
  {
    std::lock_guard<std::mutex> lock(mu_);
    cancelled_ = true;
    actions = NextActionsLocked();
  }
  Perform(actions);
}

void StreamReactor::OnDone() {
  deps_.metrics->streams_active().Decrement();
  delete this;
}

}  // namespace dog::server
