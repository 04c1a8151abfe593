// Progress reporting on stderr for long dogctl runs: a redrawn bar when the stream is a
// terminal, periodic plain lines otherwise (logs, CI). Formatting is separate from output so it
// can be tested.
#ifndef DOG_CLIENT_DOGCTL_PROGRESS_H_
#define DOG_CLIENT_DOGCTL_PROGRESS_H_

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

namespace dog::dogctl {

// "0:07", "12:05", "1:02:03" for whole seconds; "--:--" for negative or non-finite values.
std::string FormatEta(double seconds);

// A one-line bar: "[#########...........]  45/100 frames  12.5 fps  ETA 0:04". `width` is the
// number of cells inside the brackets. fps = done / elapsed (0 when elapsed <= 0); the ETA is
// (total - done) / fps, "--:--" while fps is 0. done is clamped to total; total 0 shows an empty
// bar.
std::string FormatProgressBar(uint64_t done, uint64_t total, double elapsed_s, int width = 30);

// The non-TTY form: "<label>: 45/100 frames (45%), 12.5 fps, ETA 0:04".
std::string FormatProgressLine(const std::string& label, uint64_t done, uint64_t total,
                               double elapsed_s);

// Writes progress to `out`. TTY mode redraws one line with '\r' at most every `tty_interval`;
// line mode prints a line every `line_interval`. Finish() draws the final state and ends the
// line. Not thread-safe: call from one thread.
class ProgressReporter {
 public:
  using Clock = std::chrono::steady_clock;
  ProgressReporter(std::FILE* out, bool tty, std::string label, uint64_t total,
                   std::chrono::milliseconds tty_interval = std::chrono::milliseconds(100),
                   std::chrono::milliseconds line_interval = std::chrono::seconds(2));
  // Reports `done` frames at time `now` (defaults to the clock).
  void Update(uint64_t done, Clock::time_point now = Clock::now());
  void Finish(uint64_t done, Clock::time_point now = Clock::now());

 private:
  void Draw(uint64_t done, Clock::time_point now);

  std::FILE* out_;
  bool tty_;
  std::string label_;
  uint64_t total_;
  std::chrono::milliseconds tty_interval_;
  std::chrono::milliseconds line_interval_;
  Clock::time_point start_;
  Clock::time_point last_draw_;
  bool drawn_ = false;
};

// Whether `stream` is a terminal (isatty on its descriptor).
bool IsTerminal(std::FILE* stream);

}  // namespace dog::dogctl

#endif  // DOG_CLIENT_DOGCTL_PROGRESS_H_
