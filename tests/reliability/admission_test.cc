// Queue admission bounded in time (max-queue-wait-ms; docs/reliability.md, "Overload"): while
// the oldest queued task has waited longer than the bound, new work is refused at once; work
// that waited longer when a worker (or an engine session) takes it is answered UNAVAILABLE
// without being computed. So admitted work never waits longer than the bound. The worker pool
// and the batcher are driven deterministically with blocked workers; the server test checks the
// bound on every answer's own timing.
#include <atomic>
#include <chrono>
#include <future>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "server/batcher.h"
#include "server/memory_trimmer.h"
#include "server/worker_pool.h"
#include "tests/server/server_fixture.h"
#include "tests/util/grid_builder.h"

namespace dog::server::testing {
namespace {

using std::chrono::milliseconds;
using ::testing::HasSubstr;

TEST(WorkerPoolAdmissionTest, BacklogOlderThanTheBoundRefusesNewTasks) {
  WorkerPool pool(1, 64, nullptr, milliseconds(20));
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::promise<void> running;
  ASSERT_TRUE(pool.TrySubmit([&running, released] {
    running.set_value();
    released.wait();
  }));
  running.get_future().wait();  // the only worker is busy
  std::atomic<int> ran{0};
  ASSERT_TRUE(pool.TrySubmit([&ran] { ++ran; }));  // queued, waiting
  // A young backlog admits more work.
  ASSERT_TRUE(pool.TrySubmit([&ran] { ++ran; }));
  std::this_thread::sleep_for(milliseconds(40));  // now the oldest has waited > 20 ms
  WorkerPool::Refusal refusal;
  EXPECT_FALSE(pool.TrySubmit([&ran] { ++ran; }, &refusal));
  EXPECT_TRUE(refusal.backlogged);
  EXPECT_GE(refusal.oldest_wait_ms, 40.0);
  release.set_value();
  pool.Shutdown();
  EXPECT_EQ(ran, 2);  // the refused task never ran
}

TEST(WorkerPoolAdmissionTest, WithoutABoundOnlyTheCountLimits) {
  WorkerPool pool(1, 3);
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::promise<void> running;
  ASSERT_TRUE(pool.TrySubmit([&running, released] {
    running.set_value();
    released.wait();
  }));
  running.get_future().wait();
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(pool.TrySubmit([] {}));
  std::this_thread::sleep_for(milliseconds(30));
  WorkerPool::Refusal refusal;
  EXPECT_FALSE(pool.TrySubmit([] {}, &refusal));  // full
  EXPECT_FALSE(refusal.backlogged);
  release.set_value();
}

// An engine session that blocks until released and counts the frames it computed.
class BlockingSession final : public engine::Session {
 public:
  explicit BlockingSession(std::shared_future<void> released) : released_(std::move(released)) {}
  absl::Status Run(std::span<const float>, int, std::vector<engine::Tensor>&) override {
    return absl::UnimplementedError("not used");
  }
  absl::Status RunFrames(std::span<const Grid* const> grids, const engine::FrameOptions&,
                         std::vector<engine::FrameResult>& results) override {
    started_.store(true);
    released_.wait();
    computed_ += static_cast<int>(grids.size());
    results.assign(grids.size(), engine::FrameResult{});
    return absl::OkStatus();
  }
  std::atomic<bool> started_{false};
  std::atomic<int> computed_{0};

 private:
  std::shared_future<void> released_;
};

struct Answer {
  std::promise<absl::Status> status;
};

std::unique_ptr<BatchJob> Job(const std::shared_ptr<const Grid>& grid,
                              std::shared_ptr<Answer> answer) {
  auto job = std::make_unique<BatchJob>();
  job->grid = grid;
  job->done = [answer](absl::Status s, engine::FrameResult, BatchTiming) {
    answer->status.set_value(std::move(s));
  };
  return job;
}

TEST(BatcherAdmissionTest, ModelQueueRefusesABacklogAndDropsFramesThatWaitedTooLong) {
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  auto session = std::make_unique<BlockingSession>(released);
  BlockingSession* raw = session.get();
  std::vector<DeviceSessions> sessions(1);
  sessions[0].device = "cpu";
  sessions[0].sessions.push_back(std::move(session));
  Batcher::Options options;
  options.max_batch = 1;
  options.max_queue_delay_us = 0;
  options.queue_size = 64;
  options.max_queue_wait_us = 20000;  // 20 ms
  Batcher batcher(options, std::move(sessions), nullptr);
  const auto grid = std::make_shared<const Grid>(dog::testing::MakeDemoGrid(4, 4, 1));

  auto first = std::make_shared<Answer>();
  ASSERT_TRUE(batcher.Submit(Job(grid, first)).ok());
  while (!raw->started_) std::this_thread::sleep_for(milliseconds(1));  // the session is busy
  auto queued = std::make_shared<Answer>();
  ASSERT_TRUE(batcher.Submit(Job(grid, queued)).ok());
  std::this_thread::sleep_for(milliseconds(40));
  auto late = std::make_shared<Answer>();
  const absl::Status refused = batcher.Submit(Job(grid, late));
  EXPECT_EQ(refused.code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(std::string(refused.message()),
              HasSubstr("the oldest frame in the model queue has waited"));
  EXPECT_THAT(std::string(refused.message()), HasSubstr("(max-queue-wait-ms 20)"));
  release.set_value();
  EXPECT_TRUE(first->status.get_future().get().ok());
  // The queued frame waited > 40 ms by the time the session took it: dropped, not computed.
  const absl::Status dropped = queued->status.get_future().get();
  EXPECT_EQ(dropped.code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(std::string(dropped.message()), HasSubstr("no device work was done"));
  batcher.Shutdown();
  EXPECT_EQ(raw->computed_, 1);
}

TEST(ServerAdmissionTest, NoAdmittedCallWaitsLongerThanTheBound) {
  ServerConfig config = TestConfig();
  config.workers = 1;
  config.max_queue_wait_ms = 5;
  absl::StatusOr<std::unique_ptr<DogServer>> server = DogServer::Start(config);
  ASSERT_TRUE(server.ok()) << server.status();
  client::ClientOptions options;
  options.deadline = milliseconds(60000);
  absl::StatusOr<client::DogClient> client =
      client::DogClient::Connect((*server)->address(), options);
  ASSERT_TRUE(client.ok());
  // Heavy frames (tens of ms each), 8 at once on one worker: most must wait longer than 5 ms.
  const v1::InferenceRequest heavy =
      RequestFor(dog::testing::MakeDemoGrid(1200, 1200, 4), PlaneDtype::kUint8);
  constexpr int kCalls = 8;
  std::vector<absl::StatusOr<v1::InferenceResponse>> results(kCalls, absl::UnknownError(""));
  std::vector<std::thread> threads;
  for (int i = 0; i < kCalls; ++i) {
    threads.emplace_back([&, i] { results[i] = client->Baseline(heavy); });
  }
  for (auto& t : threads) t.join();
  int ok = 0, refused = 0;
  for (const auto& r : results) {
    if (r.ok()) {
      ++ok;
      EXPECT_LE(r->timing().queue_us(), 5000.0) << "an admitted call waited longer than 5 ms";
    } else {
      ++refused;
      EXPECT_EQ(r.status().code(), absl::StatusCode::kUnavailable) << r.status();
      EXPECT_THAT(std::string(r.status().message()), HasSubstr("waited"));
      EXPECT_THAT(std::string(r.status().message()), HasSubstr("max-queue-wait-ms 5"));
    }
  }
  EXPECT_GE(ok, 1);
  EXPECT_GE(refused, 1);
  EXPECT_THAT(
      (*server)->metrics().SerializeText(),
      HasSubstr(absl::StrCat("dog_rejected_requests_total{reason=\"queue_full\"} ", refused)));
  (*server)->Shutdown();
}

TEST(MemoryTrimmerTest, TrimsOnlyWhileIdle) {
  std::atomic<bool> idle{false};
  MemoryTrimmer trimmer(milliseconds(5), [&idle] { return idle.load(); });
  std::this_thread::sleep_for(milliseconds(60));
  EXPECT_EQ(trimmer.trims(), 0);  // busy: never trimmed
#if defined(__GLIBC__)
  idle = true;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (trimmer.trims() == 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(milliseconds(5));
  }
  EXPECT_GT(trimmer.trims(), 0);
#endif
}

}  // namespace
}  // namespace dog::server::testing
