// Known answers for ROC, AUC, confusion metrics and heading errors. The expected values were
// computed with training/dogtrain/metrics.py on the same inputs (the generating expressions are
// repeated in each test), so the training pipeline and dogctl eval agree by construction.
#include "core/eval/roc.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/eval/classification.h"
#include "core/eval/heading.h"
#include "gtest/gtest.h"

namespace dog::eval {
namespace {

double AucOf(const std::vector<float>& scores, const std::vector<uint8_t>& positive) {
  return Auc(ComputeRoc(scores, positive));
}

TEST(RocTest, PerfectReversedAndTiedScores) {
  EXPECT_DOUBLE_EQ(AucOf({0.9f, 0.8f, 0.2f, 0.1f}, {1, 1, 0, 0}), 1.0);
  EXPECT_DOUBLE_EQ(AucOf({0.1f, 0.2f, 0.8f, 0.9f}, {1, 1, 0, 0}), 0.0);
  // All scores equal: one diagonal step.
  const RocCurve tied =
      ComputeRoc(std::vector<float>{0.5f, 0.5f, 0.5f, 0.5f}, std::vector<uint8_t>{1, 0, 1, 0});
  ASSERT_EQ(tied.fpr.size(), 2u);
  EXPECT_DOUBLE_EQ(Auc(tied), 0.5);
}

TEST(RocTest, KnownPairsAndThresholds) {
  // pos 0.9, 0.4; neg 0.6, 0.2: 3 of 4 pairs ordered.
  const RocCurve c =
      ComputeRoc(std::vector<float>{0.9f, 0.4f, 0.6f, 0.2f}, std::vector<uint8_t>{1, 1, 0, 0});
  EXPECT_DOUBLE_EQ(Auc(c), 0.75);
  ASSERT_EQ(c.thresholds.size(), 5u);
  EXPECT_TRUE(std::isinf(c.thresholds[0]));
  EXPECT_FLOAT_EQ(c.thresholds[1], 0.9f);
  EXPECT_FLOAT_EQ(c.thresholds[4], 0.2f);
  EXPECT_EQ(c.positives, 2);
  EXPECT_EQ(c.negatives, 2);
  EXPECT_DOUBLE_EQ(c.tpr[2], 0.5);  // threshold 0.6: one positive, one negative above
  EXPECT_DOUBLE_EQ(c.fpr[2], 0.5);
}

TEST(RocTest, NoPositivesOrNoNegatives) {
  const RocCurve none = ComputeRoc(std::vector<float>{0.1f, 0.7f}, std::vector<uint8_t>{0, 0});
  for (double t : none.tpr) EXPECT_EQ(t, 0.0);
  EXPECT_DOUBLE_EQ(Auc(none), 0.0);
  const RocCurve all = ComputeRoc(std::vector<float>{0.1f, 0.7f}, std::vector<uint8_t>{1, 1});
  for (double f : all.fpr) EXPECT_EQ(f, 0.0);
  EXPECT_DOUBLE_EQ(Auc(all), 0.0);
}

// Python: i = arange(2000); scores = floor(((i*7919) % 997) / 997 * 64) / 64 (float32);
// pos = ((i*31) % 17) < scores*17*0.8 + 3. metrics.roc_curve -> 65 points, AUC
// 0.7723050523792715, point 10: fpr 0.02871410736579276, tpr 0.24103419516263552, thr 0.84375;
// classification_metrics(scores >= 0.5): tp 800 fp 201 fn 399 tn 600.
TEST(RocTest, MatchesTrainingMetricsOnTiedSet) {
  std::vector<float> scores;
  std::vector<uint8_t> positive;
  Confusion confusion;
  for (int i = 0; i < 2000; ++i) {
    const double s = std::floor(static_cast<double>((i * 7919) % 997) / 997.0 * 64.0) / 64.0;
    scores.push_back(static_cast<float>(s));
    const bool pos = static_cast<double>((i * 31) % 17) < s * 17 * 0.8 + 3;
    positive.push_back(pos ? 1 : 0);
    confusion.Add(s >= 0.5, pos);
  }
  const RocCurve c = ComputeRoc(scores, positive);
  ASSERT_EQ(c.fpr.size(), 65u);
  EXPECT_EQ(c.positives, 1199);
  EXPECT_NEAR(Auc(c), 0.7723050523792715, 1e-12);
  EXPECT_NEAR(c.fpr[10], 0.02871410736579276, 1e-15);
  EXPECT_NEAR(c.tpr[10], 0.24103419516263552, 1e-15);
  EXPECT_DOUBLE_EQ(c.thresholds[10], 0.84375);
  const ClassificationMetrics m = MetricsOf(confusion);
  EXPECT_EQ(m.confusion.tp, 800);
  EXPECT_EQ(m.confusion.fp, 201);
  EXPECT_EQ(m.confusion.fn, 399);
  EXPECT_EQ(m.confusion.tn, 600);
  EXPECT_NEAR(m.accuracy, 0.7, 1e-15);
  EXPECT_NEAR(m.precision, 0.7992007992007992, 1e-15);
  EXPECT_NEAR(m.recall, 0.6672226855713094, 1e-15);
  EXPECT_NEAR(m.f1, 0.7272727272727272, 1e-15);
}

// Python: scores = float32((k * 0.6180339887498949) % 1.0) for k < 5000;
// pos = ((k*13) % 7) / 7 < float64(score) * 0.9 + 0.05 -> 5001 points, 2859 positives,
// AUC 0.8098944000271846.
TEST(RocTest, MatchesTrainingMetricsOnDistinctScores) {
  std::vector<float> scores;
  std::vector<uint8_t> positive;
  for (int k = 0; k < 5000; ++k) {
    const float s = static_cast<float>(std::fmod(k * 0.6180339887498949, 1.0));
    scores.push_back(s);
    positive.push_back(
        static_cast<double>((k * 13) % 7) / 7.0 < static_cast<double>(s) * 0.9 + 0.05 ? 1 : 0);
  }
  const RocCurve c = ComputeRoc(scores, positive);
  EXPECT_EQ(c.fpr.size(), 5001u);
  EXPECT_EQ(c.positives, 2859);
  EXPECT_NEAR(Auc(c), 0.8098944000271846, 1e-12);
  const RocCurve small = Downsample(c, 100);
  ASSERT_EQ(small.fpr.size(), 100u);
  EXPECT_EQ(small.fpr.front(), 0.0);
  EXPECT_EQ(small.tpr.back(), 1.0);
  EXPECT_NEAR(Auc(small), Auc(c), 0.01);
}

TEST(ClassificationTest, MatchesTrainingMetrics) {
  // metrics.classification_metrics([1,1,0,0,1], [1,0,0,1,1]).
  Confusion c;
  const int pred[] = {1, 1, 0, 0, 1}, truth[] = {1, 0, 0, 1, 1};
  for (int i = 0; i < 5; ++i) c.Add(pred[i] != 0, truth[i] != 0);
  const ClassificationMetrics m = MetricsOf(c);
  EXPECT_EQ(c.tp, 2);
  EXPECT_EQ(c.fp, 1);
  EXPECT_EQ(c.fn, 1);
  EXPECT_EQ(c.tn, 1);
  EXPECT_DOUBLE_EQ(m.accuracy, 0.6);
  EXPECT_DOUBLE_EQ(m.precision, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(m.recall, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(m.f1, 2.0 / 3.0);
  const ClassificationMetrics empty = MetricsOf(Confusion{});
  EXPECT_EQ(empty.accuracy, 0.0);
  EXPECT_EQ(empty.f1, 0.0);
}

TEST(HeadingTest, AngleDifferenceWrapsAndStatsMatchTraining) {
  EXPECT_NEAR(AngleDifference(179.0 * M_PI / 180, -179.0 * M_PI / 180) * 180 / M_PI, 2.0, 1e-9);
  // metrics.heading_error_stats([0.1, 3.0, -3.0, 1.0], [0.0, -3.0, 3.0, -1.0])
  const HeadingErrorStats s = HeadingErrors(std::vector<double>{0.1, 3.0, -3.0, 1.0},
                                            std::vector<double>{0.0, -3.0, 3.0, -1.0});
  EXPECT_EQ(s.count, 4);
  EXPECT_NEAR(s.mean_deg, 38.19294570512126, 1e-9);
  EXPECT_NEAR(s.std_deg, 44.316394440500325, 1e-9);
  const HeadingErrorStats none = HeadingErrors({}, {});
  EXPECT_EQ(none.count, 0);
  EXPECT_TRUE(std::isnan(none.mean_deg));
}

}  // namespace
}  // namespace dog::eval
