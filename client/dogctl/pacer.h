// Paces frames by their timestamps (dogctl --rate realtime): frame k is released at
// start + (timestamp_k - timestamp_0). Frames whose time has passed are released at once;
// timestamps going backwards never wait.
#ifndef DOG_CLIENT_DOGCTL_PACER_H_
#define DOG_CLIENT_DOGCTL_PACER_H_

#include <chrono>
#include <cstdint>
#include <optional>
#include <thread>

namespace dog::dogctl {

class Pacer {
 public:
  using Clock = std::chrono::steady_clock;
  explicit Pacer(bool realtime) : realtime_(realtime) {}

  // When the frame with `timestamp_us` is due (the first call fixes the time origin).
  Clock::time_point DueTime(int64_t timestamp_us, Clock::time_point now = Clock::now()) {
    if (!realtime_) return now;
    if (!origin_.has_value()) origin_ = Origin{now, timestamp_us};
    const int64_t offset_us = timestamp_us - origin_->timestamp_us;
    if (offset_us <= 0) return origin_->start;
    return origin_->start + std::chrono::microseconds(offset_us);
  }
  // Sleeps until the frame is due.
  void Wait(int64_t timestamp_us) { std::this_thread::sleep_until(DueTime(timestamp_us)); }

 private:
  struct Origin {
    Clock::time_point start;
    int64_t timestamp_us;
  };
  bool realtime_;
  std::optional<Origin> origin_;
};

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_PACER_H_
