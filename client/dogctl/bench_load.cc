#include "client/dogctl/bench_load.h"

#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <thread>
#include <unordered_map>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "grpcpp/channel.h"
#include "grpcpp/generic/generic_stub.h"
#include "grpcpp/support/slice.h"

namespace dog::dogctl {
namespace {

using Clock = std::chrono::steady_clock;

double MicrosBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

ServerStages StagesOf(const v1::InferenceResponse& r) {
  const v1::StageTiming& t = r.timing();
  return {t.decode_us(),      t.queue_us(),  t.preprocess_us(), t.infer_us(),
          t.postprocess_us(), t.encode_us(), t.total_us()};
}

const char* MethodOf(v1::Task task) {
  switch (task) {
    case v1::TASK_SEGMENT:
      return "/dog.v1.DogInference/Segment";
    case v1::TASK_ORIENT:
      return "/dog.v1.DogInference/Orient";
    default:
      return "/dog.v1.DogInference/Baseline";
  }
}

// Counting gate for outstanding requests.
class Slots {
 public:
  explicit Slots(int limit) : limit_(limit) {}
  void Acquire() {
    std::unique_lock lock(mu_);
    cv_.wait(lock, [&] { return used_ < limit_; });
    ++used_;
  }
  void Release() {
    {
      std::lock_guard lock(mu_);
      --used_;
    }
    cv_.notify_all();
  }
  // Lifts the limit (a broken stream must not leave a writer waiting for answers).
  void Unblock() {
    {
      std::lock_guard lock(mu_);
      limit_ = 1 << 30;
    }
    cv_.notify_all();
  }
  void WaitIdle() {
    std::unique_lock lock(mu_);
    cv_.wait(lock, [&] { return used_ == 0; });
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  int limit_;
  int used_ = 0;
};

// The times at which an open-loop or scheduled step issues requests; nullopt-like end via bool.
class Arrivals {
 public:
  Arrivals(const StepSpec& step, Clock::time_point start)
      : step_(step),
        start_(start),
        poisson_(step.rate > 0 ? step.rate : 1.0, step.seed),
        next_(start) {}
  bool Next(Clock::time_point* due) {
    if (step_.mode == StepSpec::Mode::kSchedule) {
      if (index_ >= step_.schedule.size()) return false;
      *due = start_ + step_.schedule[index_++];
      return true;
    }
    next_ += std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(poisson_.NextGapSeconds()));
    *due = next_;
    return true;
  }

 private:
  const StepSpec& step_;
  Clock::time_point start_;
  PoissonArrivals poisson_;
  Clock::time_point next_;
  std::size_t index_ = 0;
};

// Asynchronous unary calls on one completion queue. `next` numbers the calls (and picks their
// request) across every driver of a step.
class UnaryDriver {
 public:
  // `payloads`: the requests serialised, or empty to serialise each call's request.
  UnaryDriver(const client::DogClient& client, const std::vector<v1::InferenceRequest>& requests,
              std::span<const grpc::Slice> payloads, const LoadSettings& settings, SampleSink& sink,
              Slots& slots, std::atomic<uint64_t>& next)
      : client_(client),
        stub_(client.channel()),
        requests_(requests),
        payloads_(payloads),
        method_(MethodOf(settings.task)),
        shared_memory_(settings.shared_memory),
        sink_(sink),
        slots_(slots),
        next_(next) {
    poller_ = std::thread([this] { Poll(); });
  }
  ~UnaryDriver() {
    slots_.WaitIdle();
    cq_.Shutdown();
    poller_.join();
  }
  // After Acquire() on the slots. `on_done` runs on the poller thread after each answer.
  void Issue(Clock::time_point due) {
    auto call = std::make_unique<Call>();
    call->due = due;
    call->index = next_++;
    const std::size_t which = call->index % requests_.size();
    const auto t0 = Clock::now();
    grpc::Slice slice;
    if (shared_memory_ != nullptr) {
      // The planes are in shared memory already; the request names this call's answer slot.
      call->slot = shared_memory_->AcquireSlot();
      v1::InferenceRequest request = requests_[which];
      *request.mutable_output_shared_memory() = shared_memory_->OutputRef(call->slot);
      slice = grpc::Slice(request.SerializeAsString());
    } else {
      slice =
          payloads_.empty() ? grpc::Slice(requests_[which].SerializeAsString()) : payloads_[which];
    }
    grpc::ByteBuffer buffer(&slice, 1);  // shares the slice's bytes (reference counted)
    call->send_us = MicrosBetween(t0, Clock::now());
    client_.PrepareContext(&call->context);
    Call* raw = call.get();
    {
      std::lock_guard lock(mu_);
      calls_.emplace(raw, std::move(call));
    }
    raw->reader = stub_.PrepareUnaryCall(&raw->context, method_, buffer, &cq_);
    raw->reader->StartCall();
    raw->reader->Finish(&raw->response, &raw->status, raw);
  }
  std::function<void()> on_done;

 private:
  struct Call {
    grpc::ClientContext context;
    grpc::ByteBuffer response;
    grpc::Status status;
    std::unique_ptr<grpc::GenericClientAsyncResponseReader> reader;
    Clock::time_point due;
    uint64_t index = 0;
    double send_us = 0;
    int slot = -1;  // answer slot in shared memory
  };

  void Poll() {
    void* tag = nullptr;
    bool ok = false;
    while (cq_.Next(&tag, &ok)) {
      std::unique_ptr<Call> call;
      {
        std::lock_guard lock(mu_);
        auto it = calls_.find(static_cast<Call*>(tag));
        if (it == calls_.end()) continue;
        call = std::move(it->second);
        calls_.erase(it);
      }
      Sample sample;
      sample.index = call->index;
      sample.send_us = call->send_us;
      if (call->status.ok()) {
        const auto t0 = Clock::now();
        std::vector<grpc::Slice> slices;
        std::string bytes;
        v1::InferenceResponse response;
        if (call->response.Dump(&slices).ok()) {
          for (const grpc::Slice& s : slices) {
            bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
          }
        }
        if (response.ParseFromString(bytes)) {
          sample.server = StagesOf(response);
          sample.response_bytes = static_cast<double>(bytes.size());
        } else {
          sample.code = "DATA_LOSS";
        }
        if (shared_memory_ != nullptr && sample.code == "OK" &&
            !shared_memory_->region().Labels(response).ok()) {
          sample.code = "DATA_LOSS";  // the answer does not point into the region
        }
        const auto t1 = Clock::now();
        sample.recv_us = MicrosBetween(t0, t1);
        sample.latency_us = MicrosBetween(call->due, t1);
      } else {
        sample.code =
            absl::StatusCodeToString(static_cast<absl::StatusCode>(call->status.error_code()));
        sample.latency_us = MicrosBetween(call->due, Clock::now());
      }
      sink_.Add(std::move(sample));
      if (call->slot >= 0) shared_memory_->ReleaseSlot(call->slot);
      call.reset();
      slots_.Release();
      if (on_done) on_done();
    }
  }

  const client::DogClient& client_;
  grpc::GenericStub stub_;
  const std::vector<v1::InferenceRequest>& requests_;
  const std::span<const grpc::Slice> payloads_;
  std::string method_;
  BenchSharedMemory* shared_memory_;
  SampleSink& sink_;
  Slots& slots_;
  grpc::CompletionQueue cq_;
  std::mutex mu_;
  std::unordered_map<Call*, std::unique_ptr<Call>> calls_;
  std::atomic<uint64_t>& next_;
  std::thread poller_;
};

absl::Status RunUnary(std::span<const client::DogClient> clients,
                      const std::vector<v1::InferenceRequest>& requests,
                      const LoadSettings& settings, const StepSpec& step,
                      const std::atomic<bool>& stop, SampleSink& sink) {
  const bool closed = step.mode == StepSpec::Mode::kClosed;
  // Declared before the drivers: their pollers call on_done until the drivers are destroyed.
  std::mutex mu;
  std::condition_variable cv;
  int completed = 0;
  Slots slots(closed ? step.concurrency : step.max_outstanding);
  std::atomic<uint64_t> next{0};
  std::vector<grpc::Slice> payloads;
  if (!settings.serialize_per_call && settings.shared_memory == nullptr) {
    payloads.reserve(requests.size());
    for (const v1::InferenceRequest& r : requests) payloads.emplace_back(r.SerializeAsString());
  }
  std::vector<std::unique_ptr<UnaryDriver>> drivers;
  for (const client::DogClient& client : clients) {
    drivers.push_back(
        std::make_unique<UnaryDriver>(client, requests, payloads, settings, sink, slots, next));
  }
  std::size_t turn = 0;
  auto issue = [&](Clock::time_point due) { drivers[turn++ % drivers.size()]->Issue(due); };
  if (closed) {
    for (auto& driver : drivers) {
      driver->on_done = [&] {
        {
          std::lock_guard lock(mu);
          ++completed;
        }
        cv.notify_one();
      };
    }
    for (int i = 0; i < step.concurrency; ++i) {
      slots.Acquire();
      issue(Clock::now());
    }
    // Refill from this thread: one new request per answer, until stopped.
    while (!stop.load()) {
      std::unique_lock lock(mu);
      cv.wait_for(lock, std::chrono::milliseconds(20), [&] { return completed > 0; });
      int refill = completed;
      completed = 0;
      lock.unlock();
      for (int i = 0; i < refill && !stop.load(); ++i) {
        slots.Acquire();
        issue(Clock::now());
      }
    }
    return absl::OkStatus();  // the drivers' destructors drain
  }
  Arrivals arrivals(step, Clock::now());
  Clock::time_point due;
  while (!stop.load() && arrivals.Next(&due)) {
    std::this_thread::sleep_until(due);
    slots.Acquire();
    issue(due);
  }
  return absl::OkStatus();
}

absl::Status RunStream(const client::DogClient& client,
                       const std::vector<v1::InferenceRequest>& requests,
                       const LoadSettings& settings, const StepSpec& step,
                       const std::atomic<bool>& stop, SampleSink& sink) {
  auto session = client.OpenStream(std::nullopt);
  if (!session.ok()) return session.status();
  const bool closed = step.mode == StepSpec::Mode::kClosed;
  Slots slots(closed ? step.concurrency : step.max_outstanding);
  BenchSharedMemory* shared_memory = settings.shared_memory;
  struct Sent {
    uint64_t sequence = 0;
    Clock::time_point due;
    int slot = -1;  // answer slot in shared memory
  };
  std::mutex mu;
  std::deque<Sent> pending;  // answers come in request order
  std::thread reader([&] {
    while (auto response = (*session)->Read()) {
      Sent sent;
      {
        std::lock_guard lock(mu);
        if (pending.empty()) break;
        sent = pending.front();
        pending.pop_front();
      }
      Sample sample;
      sample.index = sent.sequence;
      sample.latency_us = MicrosBetween(sent.due, Clock::now());
      if (response->status().code() == 0) {
        sample.server = StagesOf(response->response());
        sample.response_bytes = static_cast<double>(response->response().ByteSizeLong());
        if (shared_memory != nullptr &&
            !shared_memory->region().Labels(response->response()).ok()) {
          sample.code = "DATA_LOSS";  // the answer does not point into the region
        }
      } else {
        sample.code =
            absl::StatusCodeToString(static_cast<absl::StatusCode>(response->status().code()));
      }
      sink.Add(std::move(sample));
      if (sent.slot >= 0) shared_memory->ReleaseSlot(sent.slot);
      slots.Release();
    }
    slots.Unblock();
  });
  Arrivals arrivals(step, Clock::now());
  uint64_t sequence = 0;
  bool broken = false;
  while (!stop.load() && !broken) {
    Clock::time_point due = Clock::now();
    if (!closed) {
      if (!arrivals.Next(&due)) break;
      std::this_thread::sleep_until(due);
    }
    slots.Acquire();
    if (closed) due = Clock::now();
    v1::StreamRequest request;
    request.set_sequence(sequence);
    request.set_task(settings.task);
    *request.mutable_request() = requests[sequence % requests.size()];
    Sent sent{.sequence = sequence, .due = due};
    if (shared_memory != nullptr) {
      // The planes are in shared memory already; the frame names its answer slot.
      sent.slot = shared_memory->AcquireSlot();
      *request.mutable_request()->mutable_output_shared_memory() =
          shared_memory->OutputRef(sent.slot);
    }
    {
      std::lock_guard lock(mu);
      pending.push_back(sent);
    }
    ++sequence;
    broken = !(*session)->Write(request);
  }
  (*session)->WritesDone();
  reader.join();
  const absl::Status status = (*session)->Finish();
  // Frames the stream never answered.
  std::lock_guard lock(mu);
  for (const Sent& p : pending) {
    Sample sample;
    sample.index = p.sequence;
    sample.code =
        absl::StatusCodeToString(status.ok() ? absl::StatusCode::kUnavailable : status.code());
    sample.latency_us = MicrosBetween(p.due, Clock::now());
    sink.Add(std::move(sample));
    if (p.slot >= 0) shared_memory->ReleaseSlot(p.slot);
  }
  if (!status.ok()) return absl::Status(status.code(), absl::StrCat("stream: ", status.message()));
  return absl::OkStatus();
}

}  // namespace

void SampleSink::Add(Sample sample) {
  std::lock_guard lock(mu_);
  samples_.push_back(std::move(sample));
}

std::vector<Sample> SampleSink::Take() {
  std::lock_guard lock(mu_);
  return std::exchange(samples_, {});
}

absl::Status RunStep(std::span<const client::DogClient> clients,
                     const std::vector<v1::InferenceRequest>& requests,
                     const LoadSettings& settings, const StepSpec& step,
                     const std::atomic<bool>& stop, SampleSink& sink) {
  if (requests.empty()) return absl::InvalidArgumentError("bench: no frames to send");
  if (clients.empty()) return absl::InvalidArgumentError("bench: no client");
  return settings.stream ? RunStream(clients.front(), requests, settings, step, stop, sink)
                         : RunUnary(clients, requests, settings, step, stop, sink);
}

}  // namespace dog::dogctl
