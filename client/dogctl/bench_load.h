// The load side of dogctl bench: issues requests in one of three modes until told to stop, then
// waits for every outstanding answer, and records one Sample per answer.
//   * closed loop: `concurrency` requests outstanding at all times (a new one when one returns);
//   * open loop: requests at Poisson arrival times of `rate` per second, latency counted from the
//     scheduled arrival (so a client that falls behind shows it, no coordinated omission);
//   * schedule: requests at given offsets (replay at the recording's own timing).
// Unary calls run asynchronously through gRPC's generic stub on one completion queue, so the
// client measures its own serialisation (send) and parsing (receive) time per request. Unless
// `serialize_per_call`, every request is serialised once per step, before it starts, and the calls
// share those bytes (the requests' size once more in memory): a 600 x 600 frame is 2.5-10 MB, and
// serialising it into fresh memory for every call cost the client 14 ms per UINT8 frame on a
// 2-core VM, all of it in the measured latency, none of it the server's. Stream mode
// sends all requests over one Stream call (frames in flight = concurrency in closed loop); there
// send/receive time is not measured separately (gRPC serialises inside Write/Read).
#ifndef DOG_CLIENT_DOGCTL_BENCH_LOAD_H_
#define DOG_CLIENT_DOGCTL_BENCH_LOAD_H_

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <span>
#include <vector>

#include "absl/status/status.h"
#include "client/dog_client.h"
#include "client/dogctl/bench_shared_memory.h"
#include "client/dogctl/bench_stats.h"
#include "dog/v1/inference.pb.h"

namespace dog::dogctl {

// Thread-safe collector of samples, drained window by window.
class SampleSink {
 public:
  void Add(Sample sample);
  std::vector<Sample> Take();

 private:
  std::mutex mu_;
  std::vector<Sample> samples_;
};

struct StepSpec {
  enum class Mode { kClosed, kOpen, kSchedule } mode = Mode::kClosed;
  int concurrency = 1;
  double rate = 0.0;  // kOpen, requests per second
  uint64_t seed = 1;  // kOpen
  // kSchedule: offset of request k from the start (request k uses frame k % frames).
  std::vector<std::chrono::microseconds> schedule;
  int max_outstanding = 4096;  // open loop / schedule: later requests wait for a free slot
};

struct LoadSettings {
  v1::Task task = v1::TASK_BASELINE;
  bool stream = false;
  bool serialize_per_call = false;  // unary: serialise each call's request anew (the client's cost)
  std::chrono::milliseconds deadline{5000};  // per request (unary) / per frame budget (stream)
  // Unary, closed loop: planes and answers through this shared memory (null: through gRPC).
  // Every call's request names a free answer slot of it, so it is serialised per call.
  BenchSharedMemory* shared_memory = nullptr;
};

// Runs one step until `stop` becomes true (kSchedule: also when the schedule is done), then
// drains. `requests` are cycled in order. Unary calls rotate over `clients` (one completion
// queue and poller thread each); a stream runs on the first. A stream that breaks ends the step
// with its status. Sample::code of requests that were cut off by a broken stream is the
// stream's status. `clients` must not be empty.
absl::Status RunStep(std::span<const client::DogClient> clients,
                     const std::vector<v1::InferenceRequest>& requests,
                     const LoadSettings& settings, const StepSpec& step,
                     const std::atomic<bool>& stop, SampleSink& sink);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_BENCH_LOAD_H_
