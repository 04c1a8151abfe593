// dogctl bench's measurement logic on known distributions: window summaries, the stability rule,
// Poisson inter-arrival times, the replay schedule and deadline misses, the CSV header.
#include "client/dogctl/bench_stats.h"

#include <cmath>
#include <vector>

#include "client/dogctl/bench_output.h"
#include "client/dogctl/replay_bench.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dog::dogctl {
namespace {

TEST(BenchStatsTest, SummarizesUniformLatenciesAndErrors) {
  std::vector<Sample> samples;
  for (int i = 1; i <= 100; ++i) {
    Sample s;
    s.latency_us = i * 10.0;  // 10 .. 1000 us
    s.send_us = 2.0;
    s.recv_us = 4.0;
    s.server.total_us = 100.0;
    s.server.infer_us = 60.0;
    samples.push_back(s);
  }
  Sample error;
  error.code = "UNAVAILABLE";
  samples.push_back(error);
  samples.push_back(error);
  const WindowStats w = Summarize(samples, 2.0);
  EXPECT_EQ(w.requests, 102u);
  EXPECT_EQ(w.ok, 100u);
  EXPECT_DOUBLE_EQ(w.throughput, 50.0);
  EXPECT_DOUBLE_EQ(w.p50_us, 500.0);  // nearest rank
  EXPECT_DOUBLE_EQ(w.p90_us, 900.0);
  EXPECT_DOUBLE_EQ(w.p99_us, 990.0);
  EXPECT_DOUBLE_EQ(w.max_us, 1000.0);
  EXPECT_DOUBLE_EQ(w.avg_us, 505.0);
  EXPECT_EQ(w.errors.at("UNAVAILABLE"), 2u);
  EXPECT_DOUBLE_EQ(w.send_us, 2.0);
  EXPECT_DOUBLE_EQ(w.server.infer_us, 60.0);
  const WindowStats empty = Summarize({}, 1.0);
  EXPECT_EQ(empty.throughput, 0.0);
  EXPECT_LT(empty.send_us, 0.0);
}

WindowStats Window(double throughput, double p99) {
  WindowStats w;
  w.ok = 10;
  w.throughput = throughput;
  w.p99_us = p99;
  return w;
}

TEST(BenchStatsTest, StabilityRule) {
  std::vector<WindowStats> h = {Window(50, 1000), Window(100, 1000), Window(104, 1040),
                                Window(98, 990)};
  EXPECT_TRUE(IsStable(h, 3, 10.0));
  EXPECT_FALSE(IsStable(h, 4, 10.0));  // the first window is far off
  EXPECT_FALSE(IsStable(h, 3, 2.0));
  EXPECT_FALSE(IsStable(h, 5, 10.0));  // not enough windows
  h.back().ok = 0;
  EXPECT_FALSE(IsStable(h, 3, 10.0));
}

TEST(BenchStatsTest, PoissonGapsHaveExponentialMoments) {
  PoissonArrivals arrivals(200.0, 7);
  const int n = 200000;
  double sum = 0, sum_sq = 0;
  int below_median = 0;
  for (int i = 0; i < n; ++i) {
    const double g = arrivals.NextGapSeconds();
    ASSERT_GT(g, 0.0);
    sum += g;
    sum_sq += g * g;
    if (g < std::log(2.0) / 200.0) ++below_median;
  }
  const double mean = sum / n, var = sum_sq / n - mean * mean;
  EXPECT_NEAR(mean, 1.0 / 200.0, 0.01 / 200.0 * 3);  // within 3 % of 5 ms
  EXPECT_NEAR(std::sqrt(var) / mean, 1.0, 0.03);     // exponential: CV = 1
  EXPECT_NEAR(static_cast<double>(below_median) / n, 0.5, 0.01);
  PoissonArrivals same(200.0, 7);
  PoissonArrivals again(200.0, 7);
  EXPECT_EQ(same.NextGapSeconds(), again.NextGapSeconds());
}

TEST(ReplayBenchTest, ScheduleAndMisses) {
  const auto schedule = ReplaySchedule({1000, 101000, 201000, 150000, 301000});
  ASSERT_EQ(schedule.size(), 5u);
  EXPECT_EQ(schedule[1].count(), 100000);
  EXPECT_EQ(schedule[3].count(), 200000);  // backwards: no earlier than the previous frame
  EXPECT_EQ(schedule[4].count(), 300000);
  std::vector<Sample> samples(4);
  samples[0].index = 0;
  samples[0].latency_us = 5000;
  samples[1].index = 1;
  samples[1].latency_us = 150000;  // late
  samples[2].index = 2;
  samples[2].code = "DEADLINE_EXCEEDED";
  samples[3].index = 3;
  samples[3].latency_us = 99000;
  const ReplayBenchResult r = ScoreReplay(samples, 100.0, 0.4);
  EXPECT_EQ(r.frames, 4u);
  EXPECT_EQ(r.missed, 2u);
  EXPECT_THAT(r.missed_frames, ::testing::ElementsAre(1, 2));
}

TEST(BenchOutputTest, CsvUsesPerfAnalyzerColumns) {
  StepResult step;
  step.level = 4;
  step.stable = true;
  step.stats.throughput = 123.4;
  step.stats.avg_us = 1000;
  step.stats.send_us = 10;
  step.stats.recv_us = 20;
  step.stats.server.total_us = 600;
  const std::string csv = BenchCsv({step});
  EXPECT_THAT(csv, ::testing::StartsWith(
                       "Concurrency,Inferences/Second,Client Send,Network+Server Send/Recv,"
                       "Server Queue,Server Compute Input,Server Compute Infer,"
                       "Server Compute Output,Client Recv,p50 latency,p90 latency,p95 latency,"
                       "p99 latency,Avg latency,"));
  EXPECT_THAT(csv, ::testing::HasSubstr("\n4,123.40,10,370,"));  // 1000 - 10 - 20 - 600
}

}  // namespace
}  // namespace dog::dogctl
