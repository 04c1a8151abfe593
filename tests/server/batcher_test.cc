// When the dynamic batcher lets a batch leave before it is full (no gRPC, no engine):
//  - an idle model runs a lone frame at once, whatever max_queue_delay_us says;
//  - a frame announced with Expect() (a request still being decoded) is waited for, and joins
//    the queued frame's batch; an announcement that is abandoned ends the wait;
//  - a busy model (a batch in flight) waits max_queue_delay_us for company, as before;
//  - wait_when_idle restores the wait for lone frames.
#include "server/batcher.h"

#include <chrono>
#include <condition_variable>
#include <future>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/util/grid_builder.h"

namespace dog::server {
namespace {

using std::chrono::milliseconds;
using ::testing::ElementsAre;

// Records the size of every batch; while `hold` is set, each batch waits for Open().
class GatedSession final : public engine::Session {
 public:
  struct Shared {
    std::mutex mu;
    std::condition_variable cv;
    bool hold = false;
    int running = 0;
    std::vector<int> batches;
    std::vector<bool> orientation;  // per batch: FrameOptions::want_orientation
  };
  explicit GatedSession(Shared* shared) : shared_(shared) {}

  absl::Status Run(std::span<const float>, int, std::vector<engine::Tensor>&) override {
    return absl::UnimplementedError("frame path only");
  }
  absl::Status RunFrames(std::span<const Grid* const> grids, const engine::FrameOptions& options,
                         std::vector<engine::FrameResult>& results) override {
    std::unique_lock<std::mutex> lock(shared_->mu);
    shared_->batches.push_back(static_cast<int>(grids.size()));
    shared_->orientation.push_back(options.want_orientation);
    ++shared_->running;
    shared_->cv.notify_all();
    shared_->cv.wait(lock, [&] { return !shared_->hold; });
    --shared_->running;
    results.assign(grids.size(), engine::FrameResult{});
    return absl::OkStatus();
  }

 private:
  Shared* const shared_;
};

struct Answer {
  absl::Status status;
  BatchTiming timing;
};

class BatcherTest : public ::testing::Test {
 protected:
  void Start(int sessions, int max_queue_delay_us, bool wait_when_idle) {
    DeviceSessions device;
    device.device = "cpu";
    for (int i = 0; i < sessions; ++i) {
      device.sessions.push_back(std::make_unique<GatedSession>(&shared_));
    }
    std::vector<DeviceSessions> devices;
    devices.push_back(std::move(device));
    Batcher::Options options;
    options.max_batch = 4;
    options.max_queue_delay_us = max_queue_delay_us;
    options.wait_when_idle = wait_when_idle;
    batcher_ = std::make_unique<Batcher>(options, std::move(devices), nullptr);
  }

  std::future<Answer> Submit(ExpectedFrame expected = {}, bool want_orientation = false) {
    auto promise = std::make_shared<std::promise<Answer>>();
    std::future<Answer> answer = promise->get_future();
    auto job = std::make_unique<BatchJob>();
    job->grid = grid_;
    job->options.want_orientation = want_orientation;
    job->expected = std::move(expected);
    job->done = [promise](absl::Status s, engine::FrameResult, BatchTiming t) {
      promise->set_value({std::move(s), t});
    };
    batcher_->Submit(std::move(job)).IgnoreError();
    return answer;
  }

  void Hold(bool hold) {
    std::lock_guard<std::mutex> lock(shared_.mu);
    shared_.hold = hold;
    shared_.cv.notify_all();
  }
  void WaitUntilRunning(int batches) {
    std::unique_lock<std::mutex> lock(shared_.mu);
    shared_.cv.wait(lock, [&] { return shared_.running >= batches; });
  }
  std::vector<int> Batches() {
    std::lock_guard<std::mutex> lock(shared_.mu);
    return shared_.batches;
  }
  std::vector<bool> Orientation() {
    std::lock_guard<std::mutex> lock(shared_.mu);
    return shared_.orientation;
  }

  static constexpr int kLongDelayUs = 20'000'000;  // far beyond any wait a test allows
  GatedSession::Shared shared_;
  std::shared_ptr<const Grid> grid_ =
      std::make_shared<const Grid>(dog::testing::MakeDemoGrid(4, 4, 1));
  std::unique_ptr<Batcher> batcher_;
};

TEST_F(BatcherTest, ALoneFrameOfAnIdleModelRunsAtOnce) {
  Start(/*sessions=*/1, kLongDelayUs, /*wait_when_idle=*/false);
  std::future<Answer> answer = Submit();
  ASSERT_EQ(answer.wait_for(std::chrono::seconds(5)), std::future_status::ready)
      << "the frame waited for a batch to fill although nothing else was coming";
  const Answer a = answer.get();
  EXPECT_TRUE(a.status.ok()) << a.status;
  EXPECT_EQ(a.timing.batch_size, 1);
  EXPECT_LT(a.timing.queue_us, 5e6);
}

TEST_F(BatcherTest, AnAnnouncedFrameIsWaitedForAndJoinsTheBatch) {
  Start(/*sessions=*/1, kLongDelayUs, /*wait_when_idle=*/false);
  ExpectedFrame second = batcher_->Expect();
  std::future<Answer> first = Submit();
  EXPECT_EQ(first.wait_for(milliseconds(200)), std::future_status::timeout)
      << "the queued frame left although another was announced";
  std::future<Answer> joined = Submit(std::move(second));
  ASSERT_EQ(first.wait_for(std::chrono::seconds(5)), std::future_status::ready);
  ASSERT_EQ(joined.wait_for(std::chrono::seconds(5)), std::future_status::ready);
  EXPECT_EQ(first.get().timing.batch_size, 2);
  EXPECT_EQ(joined.get().timing.batch_size, 2);
  EXPECT_THAT(Batches(), ElementsAre(2));
}

// Segment frames (no angles) and Orient frames (angles) share a batch, which then decodes the
// angles; a batch of frames that do not want them leaves them on the device.
TEST_F(BatcherTest, FramesWantingOrientationShareBatchesAndTheBatchDecodesIt) {
  Start(/*sessions=*/1, kLongDelayUs, /*wait_when_idle=*/false);
  ExpectedFrame orient = batcher_->Expect();
  std::future<Answer> segment = Submit({}, /*want_orientation=*/false);
  std::future<Answer> joined = Submit(std::move(orient), /*want_orientation=*/true);
  ASSERT_EQ(segment.wait_for(std::chrono::seconds(5)), std::future_status::ready);
  ASSERT_EQ(joined.wait_for(std::chrono::seconds(5)), std::future_status::ready);
  EXPECT_EQ(segment.get().timing.batch_size, 2);
  EXPECT_EQ(joined.get().timing.batch_size, 2);
  std::future<Answer> alone = Submit({}, /*want_orientation=*/false);
  ASSERT_EQ(alone.wait_for(std::chrono::seconds(5)), std::future_status::ready);
  EXPECT_THAT(Batches(), ElementsAre(2, 1));
  EXPECT_THAT(Orientation(), ElementsAre(true, false));
}

TEST_F(BatcherTest, AnAbandonedAnnouncementEndsTheWait) {
  Start(/*sessions=*/1, kLongDelayUs, /*wait_when_idle=*/false);
  std::future<Answer> first;
  {
    ExpectedFrame never_sent = batcher_->Expect();
    first = Submit();
    EXPECT_EQ(first.wait_for(milliseconds(100)), std::future_status::timeout);
  }  // e.g. the request's grid failed to decode
  ASSERT_EQ(first.wait_for(std::chrono::seconds(5)), std::future_status::ready);
  EXPECT_EQ(first.get().timing.batch_size, 1);
}

TEST_F(BatcherTest, ABusyModelWaitsForItsBatchToFill) {
  Start(/*sessions=*/2, kLongDelayUs, /*wait_when_idle=*/false);
  Hold(true);
  std::future<Answer> running = Submit();  // idle model: leaves at once, then blocks
  WaitUntilRunning(1);
  std::future<Answer> second = Submit();  // a batch is in flight: waits for company
  EXPECT_EQ(second.wait_for(milliseconds(200)), std::future_status::timeout);
  std::future<Answer> third = Submit();  // two of four: the second session stays idle
  EXPECT_EQ(third.wait_for(milliseconds(100)), std::future_status::timeout);
  Hold(false);
  EXPECT_EQ(running.get().timing.batch_size, 1);
  // The first batch finished while 2 frames queued: the model is idle, so they left together.
  EXPECT_EQ(second.get().timing.batch_size, 2);
  EXPECT_EQ(third.get().timing.batch_size, 2);
  EXPECT_THAT(Batches(), ElementsAre(1, 2));
}

TEST_F(BatcherTest, WaitWhenIdleMakesALoneFrameWaitOutTheDelay) {
  constexpr int kDelayUs = 300'000;
  Start(/*sessions=*/1, kDelayUs, /*wait_when_idle=*/true);
  const Answer a = Submit().get();
  EXPECT_TRUE(a.status.ok()) << a.status;
  EXPECT_EQ(a.timing.batch_size, 1);
  EXPECT_GE(a.timing.queue_us, kDelayUs * 0.9);
}

}  // namespace
}  // namespace dog::server
