// A frame announced to its servable before it is decoded (Servable::ExpectFrame): while one is
// held, a batching servable knows that another frame for the model is on its way, and an idle
// model does not dispatch a lone frame early in the hope that nothing else comes.
//
// Ownership: move-only; the release action runs exactly once — when Release() is called, or on
// destruction. An ExpectedFrame must not outlive the servable that issued it (the handler holds
// the servable for the whole request). Not thread-safe; one owner at a time.
#ifndef DOG_SERVER_EXPECTED_FRAME_H_
#define DOG_SERVER_EXPECTED_FRAME_H_

#include <utility>

#include "absl/functional/any_invocable.h"

namespace dog::server {

class ExpectedFrame {
 public:
  ExpectedFrame() = default;  // announces nothing (servables that do not batch)
  explicit ExpectedFrame(absl::AnyInvocable<void() &&> release) : release_(std::move(release)) {}
  ExpectedFrame(ExpectedFrame&& other) noexcept
      : release_(std::exchange(other.release_, nullptr)) {}
  ExpectedFrame& operator=(ExpectedFrame&& other) noexcept {
    if (this != &other) {
      Release();
      release_ = std::exchange(other.release_, nullptr);
    }
    return *this;
  }
  ExpectedFrame(const ExpectedFrame&) = delete;
  ExpectedFrame& operator=(const ExpectedFrame&) = delete;
  ~ExpectedFrame() { Release(); }

  // The frame has arrived (or will not come); idempotent.
  void Release() {
    if (release_) std::exchange(release_, nullptr)();
  }

 private:
  absl::AnyInvocable<void() &&> release_;
};

}  // namespace dog::server

#endif  // DOG_SERVER_EXPECTED_FRAME_H_
