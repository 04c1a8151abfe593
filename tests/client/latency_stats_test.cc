#include "client/dogctl/latency_stats.h"

#include <algorithm>
#include <random>
#include <vector>

#include "gtest/gtest.h"

namespace dog::dogctl {
namespace {

std::vector<double> Shuffled1To(int n) {
  std::vector<double> v;
  for (int i = 1; i <= n; ++i) v.push_back(i);
  std::mt19937 rng(7);
  std::shuffle(v.begin(), v.end(), rng);
  return v;
}

TEST(PercentileTest, NearestRankOnOneToHundred) {
  const std::vector<double> v = Shuffled1To(100);
  EXPECT_EQ(Percentile(v, 0), 1);
  EXPECT_EQ(Percentile(v, 1), 1);
  EXPECT_EQ(Percentile(v, 50), 50);
  EXPECT_EQ(Percentile(v, 90), 90);
  EXPECT_EQ(Percentile(v, 99), 99);
  EXPECT_EQ(Percentile(v, 99.5), 100);
  EXPECT_EQ(Percentile(v, 100), 100);
}

TEST(PercentileTest, SmallSamples) {
  EXPECT_EQ(Percentile({}, 50), 0);
  const std::vector<double> one = {4.5};
  EXPECT_EQ(Percentile(one, 0), 4.5);
  EXPECT_EQ(Percentile(one, 99), 4.5);
  // n = 4: ranks ceil(p/100 * 4): p25 -> 1st, p50 -> 2nd, p51 -> 3rd, p99 -> 4th.
  const std::vector<double> four = {40, 10, 30, 20};
  EXPECT_EQ(Percentile(four, 25), 10);
  EXPECT_EQ(Percentile(four, 50), 20);
  EXPECT_EQ(Percentile(four, 51), 30);
  EXPECT_EQ(Percentile(four, 99), 40);
}

TEST(PercentileTest, ExactRanksAreNotRoundedUp) {
  // 0.29 * 100 is 28.999... in floating point, 29.000...04 after some arithmetic; rank must be 29.
  const std::vector<double> v = Shuffled1To(100);
  EXPECT_EQ(Percentile(v, 29), 29);
  EXPECT_EQ(Percentile(v, 57), 57);
}

TEST(PercentileTest, ClampsP) {
  const std::vector<double> v = {3, 1, 2};
  EXPECT_EQ(Percentile(v, -5), 1);
  EXPECT_EQ(Percentile(v, 250), 3);
}

TEST(PercentileTest, SkewedDistributionTail) {
  // 990 fast samples of 1 ms and 10 slow ones of 100 ms: p99 is still fast, p99.1 slow.
  std::vector<double> v(990, 1.0);
  v.insert(v.end(), 10, 100.0);
  EXPECT_EQ(Percentile(v, 50), 1.0);
  EXPECT_EQ(Percentile(v, 99), 1.0);
  EXPECT_EQ(Percentile(v, 99.1), 100.0);
  EXPECT_EQ(Percentile(v, 100), 100.0);
}

TEST(LatencyStatsTest, MatchesPercentileAndMean) {
  LatencyStats stats;
  EXPECT_EQ(stats.count(), 0u);
  EXPECT_EQ(stats.Quantile(50), 0);
  EXPECT_EQ(stats.Mean(), 0);
  for (double x : Shuffled1To(10)) stats.Add(x);
  EXPECT_EQ(stats.count(), 10u);
  EXPECT_EQ(stats.Quantile(50), 5);
  EXPECT_EQ(stats.Quantile(90), 9);
  EXPECT_EQ(stats.Max(), 10);
  EXPECT_DOUBLE_EQ(stats.Mean(), 5.5);
  stats.Add(0.5);  // adding after a query re-sorts
  EXPECT_EQ(stats.Quantile(0), 0.5);
  EXPECT_EQ(stats.Max(), 10);
}

}  // namespace
}  // namespace dog::dogctl
