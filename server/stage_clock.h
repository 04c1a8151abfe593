// Steady-clock lap timer for the per-stage timing breakdown (StageTiming, microseconds).
#ifndef DOG_SERVER_STAGE_CLOCK_H_
#define DOG_SERVER_STAGE_CLOCK_H_

#include <chrono>

namespace dog::server {

using SteadyTime = std::chrono::steady_clock::time_point;

inline double MicrosBetween(SteadyTime from, SteadyTime to) {
  return std::chrono::duration<double, std::micro>(to - from).count();
}

class StageClock {
 public:
  StageClock() : last_(std::chrono::steady_clock::now()) {}
  explicit StageClock(SteadyTime start) : last_(start) {}

  // Microseconds since construction or the previous lap; starts the next lap.
  double LapUs() {
    const SteadyTime now = std::chrono::steady_clock::now();
    const double us = MicrosBetween(last_, now);
    last_ = now;
    return us;
  }

 private:
  SteadyTime last_;
};

}  // namespace dog::server

#endif  // DOG_SERVER_STAGE_CLOCK_H_
