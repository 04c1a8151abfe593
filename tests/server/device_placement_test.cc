// Several devices per model (issue: model placement across GPUs), tested without GPUs:
//  - the batcher balances frames across devices by load: an idle model's frames rotate over its
//    devices, concurrent frames spread evenly over equal devices, a slower device takes fewer,
//    and a device never runs more batches at once than it has sessions;
//  - the loader places one copy of the model and `sessions` sessions on each configured device
//    (a backend that reports two devices stands in for a two-GPU host), names them in ModelInfo,
//    and refuses a device the backend does not see, naming the model and the key.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/engine/registry.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "server/batcher.h"
#include "server/cnn_loader.h"
#include "tests/server/model_repo.h"
#include "tests/util/grid_builder.h"

namespace dog::server {
namespace {

using std::chrono::milliseconds;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

// What the fake sessions of all devices did.
struct DeviceLog {
  std::mutex mu;
  std::vector<std::string> order;           // device of each batch, in start order
  std::map<std::string, int> running;       // batches running now, per device
  std::map<std::string, int> most_running;  // the most at once, per device
};

// A session that takes `delay` per batch and records which device ran it.
class TimedSession final : public engine::Session {
 public:
  TimedSession(std::string device, milliseconds delay, DeviceLog* log)
      : device_(std::move(device)), delay_(delay), log_(log) {}

  absl::Status Run(std::span<const float>, int, std::vector<engine::Tensor>&) override {
    return absl::UnimplementedError("frame path only");
  }
  absl::Status RunFrames(std::span<const Grid* const> grids, const engine::FrameOptions&,
                         std::vector<engine::FrameResult>& results) override {
    {
      std::lock_guard<std::mutex> lock(log_->mu);
      log_->order.push_back(device_);
      const int now = ++log_->running[device_];
      log_->most_running[device_] = std::max(log_->most_running[device_], now);
    }
    std::this_thread::sleep_for(delay_);
    {
      std::lock_guard<std::mutex> lock(log_->mu);
      --log_->running[device_];
    }
    results.assign(grids.size(), engine::FrameResult{});
    return absl::OkStatus();
  }

 private:
  const std::string device_;
  const milliseconds delay_;
  DeviceLog* const log_;
};

// Counts the observer calls per device.
class CountingObserver final : public BatchObserver {
 public:
  void OnQueueDepth(std::size_t) override {}
  void OnDeviceInFlight(const std::string& device, int frames) override {
    std::lock_guard<std::mutex> lock(mu_);
    in_flight_[device] = frames;
  }
  void OnBatch(const std::string& device, int frames, double) override {
    std::lock_guard<std::mutex> lock(mu_);
    computed_[device] += frames;
  }
  void OnDropped(bool) override {}

  std::map<std::string, int> in_flight() {
    std::lock_guard<std::mutex> lock(mu_);
    return in_flight_;
  }
  std::map<std::string, int> computed() {
    std::lock_guard<std::mutex> lock(mu_);
    return computed_;
  }

 private:
  std::mutex mu_;
  std::map<std::string, int> in_flight_;
  std::map<std::string, int> computed_;
};

struct DeviceSpec {
  std::string name;
  int sessions;
  milliseconds delay;
};

std::vector<DeviceSessions> Devices(const std::vector<DeviceSpec>& specs, DeviceLog* log) {
  std::vector<DeviceSessions> devices;
  for (const DeviceSpec& spec : specs) {
    DeviceSessions d;
    d.device = spec.name;
    for (int s = 0; s < spec.sessions; ++s) {
      d.sessions.push_back(std::make_unique<TimedSession>(spec.name, spec.delay, log));
    }
    devices.push_back(std::move(d));
  }
  return devices;
}

Batcher::Options OneFramePerBatch() {
  Batcher::Options options;
  options.max_batch = 1;
  options.max_queue_delay_us = 0;
  options.queue_size = 1000;
  return options;
}

// Submits one frame; the future is its status.
std::future<absl::Status> SubmitFrame(Batcher& batcher, const std::shared_ptr<const Grid>& grid) {
  auto promise = std::make_shared<std::promise<absl::Status>>();
  std::future<absl::Status> done = promise->get_future();
  auto job = std::make_unique<BatchJob>();
  job->grid = grid;
  job->done = [promise](absl::Status s, engine::FrameResult, BatchTiming) {
    promise->set_value(std::move(s));
  };
  batcher.Submit(std::move(job)).IgnoreError();  // a refusal sets the future too
  return done;
}

std::map<std::string, int64_t> FramesByDevice(const Batcher& batcher) {
  std::map<std::string, int64_t> out;
  for (const DeviceLoad& load : batcher.device_loads()) out[load.device] = load.frames;
  return out;
}

std::shared_ptr<const Grid> SmallGrid() {
  return std::make_shared<const Grid>(dog::testing::MakeDemoGrid(4, 4, 1));
}

// Submits `frames` frames at once, waits for every answer (each must be OK), shuts the batcher
// down and returns the frames each device took.
std::map<std::string, int64_t> RunConcurrently(Batcher& batcher, int frames) {
  const auto grid = SmallGrid();
  std::vector<std::future<absl::Status>> answers;
  for (int i = 0; i < frames; ++i) answers.push_back(SubmitFrame(batcher, grid));
  for (auto& answer : answers) EXPECT_TRUE(answer.get().ok());
  batcher.Shutdown();
  return FramesByDevice(batcher);
}

TEST(DeviceBalancingTest, FramesOfAnIdleModelRotateOverItsDevices) {
  DeviceLog log;
  CountingObserver observer;
  Batcher batcher(OneFramePerBatch(),
                  Devices({{"cuda:0", 2, milliseconds(1)},
                           {"cuda:1", 2, milliseconds(1)},
                           {"cuda:2", 2, milliseconds(1)}},
                          &log),
                  &observer);
  const auto grid = SmallGrid();
  for (int i = 0; i < 9; ++i) ASSERT_TRUE(SubmitFrame(batcher, grid).get().ok());
  batcher.Shutdown();
  // One frame at a time: every device is idle when a frame arrives, so the least recently used
  // one takes it.
  EXPECT_THAT(log.order, ElementsAre("cuda:0", "cuda:1", "cuda:2", "cuda:0", "cuda:1", "cuda:2",
                                     "cuda:0", "cuda:1", "cuda:2"));
  EXPECT_EQ(FramesByDevice(batcher),
            (std::map<std::string, int64_t>{{"cuda:0", 3}, {"cuda:1", 3}, {"cuda:2", 3}}));
  EXPECT_EQ(observer.computed(),
            (std::map<std::string, int>{{"cuda:0", 3}, {"cuda:1", 3}, {"cuda:2", 3}}));
  EXPECT_EQ(observer.in_flight(),
            (std::map<std::string, int>{{"cuda:0", 0}, {"cuda:1", 0}, {"cuda:2", 0}}));
}

TEST(DeviceBalancingTest, TheLeastLoadedDeviceTakesTheNextFrameWhateverItsSessionCount) {
  DeviceLog log;
  Batcher batcher(OneFramePerBatch(),
                  Devices({{"big", 4, milliseconds(20)}, {"small", 1, milliseconds(20)}}, &log),
                  nullptr);
  const auto grid = SmallGrid();
  // Two frames at a time: the second goes to the device with nothing in flight, although "big"
  // has idle sessions left.
  for (int round = 0; round < 6; ++round) {
    auto first = SubmitFrame(batcher, grid);
    auto second = SubmitFrame(batcher, grid);
    ASSERT_TRUE(first.get().ok());
    ASSERT_TRUE(second.get().ok());
  }
  batcher.Shutdown();
  EXPECT_EQ(FramesByDevice(batcher), (std::map<std::string, int64_t>{{"big", 6}, {"small", 6}}));
  EXPECT_EQ(log.most_running.at("big"), 1);
}

TEST(DeviceBalancingTest, ConcurrentFramesSpreadEvenlyOverEqualDevices) {
  DeviceLog log;
  Batcher batcher(OneFramePerBatch(),
                  Devices({{"cuda:0", 2, milliseconds(10)}, {"cuda:1", 2, milliseconds(10)}}, &log),
                  nullptr);
  const std::map<std::string, int64_t> frames = RunConcurrently(batcher, 40);
  EXPECT_EQ(frames.at("cuda:0") + frames.at("cuda:1"), 40);
  EXPECT_GE(frames.at("cuda:0"), 14) << frames.at("cuda:1");
  EXPECT_GE(frames.at("cuda:1"), 14) << frames.at("cuda:0");
  // Each device ran both of its sessions at once, never more.
  EXPECT_EQ(log.most_running.at("cuda:0"), 2);
  EXPECT_EQ(log.most_running.at("cuda:1"), 2);
}

TEST(DeviceBalancingTest, ASlowerDeviceTakesFewerFrames) {
  DeviceLog log;
  Batcher batcher(OneFramePerBatch(),
                  Devices({{"slow", 1, milliseconds(40)}, {"fast", 1, milliseconds(4)}}, &log),
                  nullptr);
  const std::map<std::string, int64_t> frames = RunConcurrently(batcher, 40);
  EXPECT_EQ(frames.at("slow") + frames.at("fast"), 40);
  EXPECT_GT(frames.at("fast"), 3 * frames.at("slow"));
  EXPECT_GE(frames.at("slow"), 1);  // it was used, not starved
}

TEST(DeviceBalancingTest, ShutdownAnswersEveryQueuedFrameOnAllDevices) {
  DeviceLog log;
  Batcher batcher(OneFramePerBatch(),
                  Devices({{"cuda:0", 1, milliseconds(5)}, {"cuda:1", 1, milliseconds(5)}}, &log),
                  nullptr);
  const auto grid = SmallGrid();
  std::vector<std::future<absl::Status>> answers;
  for (int i = 0; i < 20; ++i) answers.push_back(SubmitFrame(batcher, grid));
  batcher.Shutdown();
  for (auto& answer : answers) EXPECT_TRUE(answer.get().ok());
  const std::map<std::string, int64_t> frames = FramesByDevice(batcher);
  EXPECT_EQ(frames.at("cuda:0") + frames.at("cuda:1"), 20);
  EXPECT_EQ(SubmitFrame(batcher, grid).get().code(), absl::StatusCode::kUnavailable);
}

// The cpu backend presented as a backend with two devices: loads on "device 1" run on the CPU
// like device 0, and the devices asked for are recorded.
class TwoDeviceBackend final : public engine::Backend {
 public:
  TwoDeviceBackend(std::unique_ptr<engine::Backend> cpu, std::vector<int>* loaded)
      : cpu_(std::move(cpu)), loaded_(loaded) {}
  engine::BackendInfo Describe() const override {
    engine::BackendInfo info = cpu_->Describe();
    info.name = "twin";
    info.device_count = 2;
    return info;
  }
  absl::StatusOr<std::shared_ptr<const engine::Model>> Load(
      const engine::ImportedModel& model, const engine::LoadOptions& options) const override {
    loaded_->push_back(options.device);
    engine::LoadOptions on_cpu = options;
    on_cpu.device = 0;
    return cpu_->Load(model, on_cpu);
  }

 private:
  std::unique_ptr<engine::Backend> cpu_;
  std::vector<int>* const loaded_;  // not thread-safe: the test loads from one thread
};

class DevicePlacementTest : public ::testing::Test {
 protected:
  DevicePlacementTest()
      : backends_(
            [this](const std::string& name) -> absl::StatusOr<std::unique_ptr<engine::Backend>> {
              if (name != "twin") return absl::NotFoundError(name);
              auto cpu = engine::CreateBackend("cpu");
              if (!cpu.ok()) return cpu.status();
              return std::unique_ptr<engine::Backend>(
                  std::make_unique<TwoDeviceBackend>(*std::move(cpu), &loaded_));
            },
            [] { return std::vector<std::string>{"twin"}; }) {}

  CnnLoadRequest Request(DevicePlacement devices) {
    repo_.Add("placed", "1", "alex_fcn4s_orient");
    CnnLoadRequest request;
    request.name = "placed";
    request.version = "1";
    request.path = repo_.dir() + "/placed/1/model.onnx";
    request.settings.backend = "twin";
    request.settings.sessions = 2;
    request.settings.max_batch = 1;
    request.settings.max_queue_delay_us = 0;
    request.settings.devices = std::move(devices);
    request.executor = [](absl::AnyInvocable<void() &&> task) { std::move(task)(); };
    return request;
  }

  testing::ModelRepo repo_;
  std::vector<int> loaded_;
  BackendSet backends_;
};

TEST_F(DevicePlacementTest, AllLoadsACopyWithItsSessionsOnEveryDevice) {
  auto servable = LoadCnnServable(Request(DevicePlacement{true, {}}), backends_);
  ASSERT_TRUE(servable.ok()) << servable.status();
  EXPECT_EQ(loaded_, (std::vector<int>{0, 1}));
  EXPECT_THAT((*servable)->info().devices(), ElementsAre("twin:0", "twin:1"));
  EXPECT_EQ((*servable)->info().parameters().at("sessions"), "2");
  const std::vector<DeviceLoad> loads = (*servable)->device_loads();
  ASSERT_EQ(loads.size(), 2u);
  EXPECT_EQ(loads[0].sessions, 2);
  EXPECT_EQ(loads[1].sessions, 2);

  // Frames one after another alternate between the devices, with the same answer on each.
  const Grid grid = testing::FixtureGrid(7);
  v1::InferenceRequest request;
  std::vector<std::vector<CellLabel>> labels;
  for (int i = 0; i < 4; ++i) {
    ServableTiming timing;
    absl::StatusOr<FrameResult> result = (*servable)->Run(v1::TASK_ORIENT, request, grid, &timing);
    ASSERT_TRUE(result.ok()) << result.status();
    labels.push_back(result->labels);
  }
  for (const auto& l : labels) EXPECT_EQ(l, labels.front());
  for (const DeviceLoad& load : (*servable)->device_loads()) EXPECT_EQ(load.frames, 2);
}

TEST_F(DevicePlacementTest, ListedDevicesOnlyAndMemoryCountsEveryCopy) {
  auto one = LoadCnnServable(Request(DevicePlacement{false, {1}}), backends_);
  ASSERT_TRUE(one.ok()) << one.status();
  EXPECT_EQ(loaded_, (std::vector<int>{1}));
  EXPECT_THAT((*one)->info().devices(), ElementsAre("twin:1"));
  auto both = LoadCnnServable(Request(DevicePlacement{false, {1, 0}}), backends_);
  ASSERT_TRUE(both.ok()) << both.status();
  EXPECT_THAT((*both)->info().devices(), ElementsAre("twin:1", "twin:0"));
  EXPECT_EQ((*both)->memory_bytes(), 2 * (*one)->memory_bytes());
}

TEST_F(DevicePlacementTest, ADeviceTheBackendDoesNotSeeFailsTheLoadNamingModelAndKey) {
  auto servable = LoadCnnServable(Request(DevicePlacement{false, {0, 3}}), backends_);
  ASSERT_FALSE(servable.ok());
  EXPECT_EQ(servable.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(servable.status().message()),
              HasSubstr("model \"placed\" version \"1\""));
  EXPECT_THAT(
      std::string(servable.status().message()),
      HasSubstr("devices: device 3 is not visible: the twin backend sees 2 devices (0..1)"));
  EXPECT_TRUE(loaded_.empty());  // refused before any device work
}

TEST_F(DevicePlacementTest, TheCpuBackendHasOneDevice) {
  BackendSet real;
  CnnLoadRequest request = Request(DevicePlacement{true, {}});
  request.settings.backend = "cpu";
  auto all = LoadCnnServable(request, real);
  ASSERT_TRUE(all.ok()) << all.status();
  EXPECT_THAT((*all)->info().devices(), ElementsAre("cpu"));
  request.settings.devices = DevicePlacement{false, {1}};
  auto second = LoadCnnServable(request, real);
  ASSERT_FALSE(second.ok());
  EXPECT_THAT(std::string(second.status().message()),
              HasSubstr("devices: device 1 is not visible: the cpu backend sees 1 device (0)"));
}

}  // namespace
}  // namespace dog::server
