#include "client/dogctl/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace dog::dogctl {

std::string FormatEta(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--";
  const auto total = static_cast<int64_t>(std::llround(seconds));
  const int64_t h = total / 3600, m = (total / 60) % 60, s = total % 60;
  if (h > 0) return absl::StrFormat("%d:%02d:%02d", h, m, s);
  return absl::StrFormat("%d:%02d", m, s);
}

namespace {

double Fps(uint64_t done, double elapsed_s) {
  return elapsed_s > 0 ? static_cast<double>(done) / elapsed_s : 0.0;
}

std::string Eta(uint64_t done, uint64_t total, double fps) {
  if (fps <= 0) return FormatEta(-1);
  return FormatEta(static_cast<double>(total - done) / fps);
}

}  // namespace

std::string FormatProgressBar(uint64_t done, uint64_t total, double elapsed_s, int width) {
  done = std::min(done, total);
  width = std::max(width, 1);
  const int filled = total == 0 ? 0 : static_cast<int>(done * width / total);
  const double fps = Fps(done, elapsed_s);
  const int digits = static_cast<int>(absl::StrCat(total).size());
  return absl::StrFormat("[%s%s] %*d/%d frames  %.1f fps  ETA %s", std::string(filled, '#'),
                         std::string(width - filled, '.'), digits, done, total, fps,
                         Eta(done, total, fps));
}

std::string FormatProgressLine(const std::string& label, uint64_t done, uint64_t total,
                               double elapsed_s) {
  done = std::min(done, total);
  const double fps = Fps(done, elapsed_s);
  const int percent = total == 0 ? 100 : static_cast<int>(done * 100 / total);
  return absl::StrFormat("%s: %d/%d frames (%d%%), %.1f fps, ETA %s", label, done, total, percent,
                         fps, Eta(done, total, fps));
}

ProgressReporter::ProgressReporter(std::FILE* out, bool tty, std::string label, uint64_t total,
                                   std::chrono::milliseconds tty_interval,
                                   std::chrono::milliseconds line_interval)
    : out_(out),
      tty_(tty),
      label_(std::move(label)),
      total_(total),
      tty_interval_(tty_interval),
      line_interval_(line_interval),
      start_(Clock::now()),
      last_draw_(start_) {}

void ProgressReporter::Update(uint64_t done, Clock::time_point now) {
  const auto interval = tty_ ? tty_interval_ : line_interval_;
  if (drawn_ || !tty_) {
    if (now - last_draw_ < interval) return;
  }
  Draw(done, now);
}

void ProgressReporter::Finish(uint64_t done, Clock::time_point now) {
  Draw(done, now);
  if (tty_) std::fputc('\n', out_);
  std::fflush(out_);
}

void ProgressReporter::Draw(uint64_t done, Clock::time_point now) {
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  if (tty_) {
    // \r returns to the line start; \033[K clears what a longer previous line left behind.
    std::fprintf(out_, "\r%s\033[K", FormatProgressBar(done, total_, elapsed).c_str());
  } else {
    std::fprintf(out_, "%s\n", FormatProgressLine(label_, done, total_, elapsed).c_str());
  }
  std::fflush(out_);
  last_draw_ = now;
  drawn_ = true;
}

bool IsTerminal(std::FILE* stream) { return ::isatty(::fileno(stream)) == 1; }

}  // namespace dog::dogctl
