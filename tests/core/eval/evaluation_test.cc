// Evaluation over frames: only occupied cells count, per-group and merged summaries, heading
// errors per ground-truth object, and argument checks.
#include "core/eval/evaluation.h"

#include <cmath>
#include <numbers>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "tests/util/grid_builder.h"

namespace dog::eval {
namespace {

using ::testing::HasSubstr;

// 20 x 20 free grid, a 4 x 5 box moving along +y (heading pi/2) and a 3 x 3 static box; the
// top-left 2 x 20 band is unknown (not occupied). Truth from the builder's labels.
struct Scene {
  Grid grid;
  std::vector<uint8_t> labels;
  std::vector<float> heading;
};

Scene MakeScene() {
  testing::GridBuilder b(20, 20);
  b.Free().AddUnknown(0, 0, 2, 20).AddMovingBox(5, 5, 4, 5, 0.0f, 6.0f).AddStaticBox(12, 12, 3, 3);
  Scene s{b.Build(), b.labels(), std::vector<float>(400, 0.0f)};
  for (std::size_t i = 0; i < 400; ++i) {
    if (s.labels[i] == 2) s.heading[i] = static_cast<float>(std::numbers::pi / 2);
  }
  return s;
}

TEST(EvaluationTest, CountsOccupiedCellsOnly) {
  Scene s = MakeScene();
  // The method calls the moving box and one static cell dynamic, and every free cell too (free
  // cells are not occupied, so they must not count).
  std::vector<uint8_t> predicted(400, 2);
  std::vector<float> scores(400, 1.0f);
  for (int r = 12; r < 15; ++r) {
    for (int c = 12; c < 15; ++c) {
      predicted[r * 20 + c] = (r == 12 && c == 12) ? 2 : 1;
      scores[r * 20 + c] = (r == 12 && c == 12) ? 0.9f : 0.1f;
    }
  }
  Evaluation evaluation;
  ASSERT_TRUE(
      evaluation.Add("family_a", "m", s.grid, {s.labels, s.heading}, {scores, predicted, {}}).ok());
  const MethodSummary m = evaluation.Summarize("family_a", "m");
  EXPECT_EQ(m.frames, 1);
  EXPECT_EQ(m.occupied_cells, 20 + 9);
  EXPECT_EQ(m.dynamic_cells, 20);
  EXPECT_EQ(m.at_threshold.confusion.tp, 20);
  EXPECT_EQ(m.at_threshold.confusion.fp, 1);
  EXPECT_EQ(m.at_threshold.confusion.tn, 8);
  EXPECT_EQ(m.at_threshold.confusion.fn, 0);
  EXPECT_DOUBLE_EQ(m.auc, 1.0);
  // One object of 20 cells moving along +y; the DOG velocity says the same.
  EXPECT_EQ(m.heading_velocity.count, 1);
  EXPECT_LT(m.heading_velocity.mean_deg, 2.0);
  EXPECT_EQ(m.heading_cnn.count, 0);
}

TEST(EvaluationTest, CnnHeadingsGroupsAndMerging) {
  Scene s = MakeScene();
  std::vector<uint8_t> predicted = s.labels;
  std::vector<float> scores(400, 0.0f), cnn(400, 0.0f);
  for (std::size_t i = 0; i < 400; ++i) {
    scores[i] = s.labels[i] == 2 ? 0.8f : 0.2f;
    cnn[i] = static_cast<float>(std::numbers::pi / 2 + 0.1);  // 5.73 degrees off
  }
  // The moving box as its truth record lists it: centre of rows 5-8, columns 5-9, 6 m/s.
  const std::vector<TruthObject> objects = {
      {.row = 6.5, .col = 7.0, .speed_mps = 6.0, .moving = true}};
  Evaluation evaluation;
  for (const char* group : {"a", "b", "b"}) {
    ASSERT_TRUE(
        evaluation
            .Add(group, "cnn", s.grid, {s.labels, s.heading, objects}, {scores, predicted, cnn})
            .ok());
  }
  EXPECT_THAT(evaluation.groups(), ::testing::ElementsAre("a", "b"));
  EXPECT_THAT(evaluation.methods(), ::testing::ElementsAre("cnn"));
  const MethodSummary all = evaluation.Summarize("", "cnn");
  EXPECT_EQ(all.frames, 3);
  EXPECT_EQ(all.occupied_cells, 3 * 29);
  EXPECT_DOUBLE_EQ(all.at_threshold.accuracy, 1.0);
  EXPECT_EQ(all.heading_cnn.count, 3);
  EXPECT_NEAR(all.heading_cnn.mean_deg, 0.1 * 180 / std::numbers::pi, 1e-4);
  EXPECT_EQ(all.heading_cnn_fast.count, 3);  // truly 6 m/s > 2 m/s
  EXPECT_EQ(evaluation.Summarize("b", "cnn").frames, 2);
}

// "Faster than 2 m/s" is the object's true speed, not the DOG's estimate: the DOG shows the box
// at 6 m/s, but the nearest moving truth object walks at 1.2 m/s.
TEST(EvaluationTest, FastObjectsAreChosenByTheirTrueSpeed) {
  Scene s = MakeScene();
  std::vector<float> scores(400, 0.0f);
  for (std::size_t i = 0; i < 400; ++i) scores[i] = s.labels[i] == 2 ? 0.8f : 0.2f;
  auto fast_count = [&](const std::vector<TruthObject>& objects) {
    Evaluation evaluation;
    EXPECT_TRUE(
        evaluation.Add("g", "m", s.grid, {s.labels, s.heading, objects}, {scores, s.labels, {}})
            .ok());
    const MethodSummary m = evaluation.Summarize("g", "m");
    EXPECT_EQ(m.heading_velocity.count, 1);  // every object counts in the overall errors
    return m.heading_velocity_fast.count;
  };
  const TruthObject walker{.row = 6.5, .col = 7.0, .speed_mps = 1.2, .moving = true};
  const TruthObject far_car{.row = 18.0, .col = 18.0, .speed_mps = 9.0, .moving = true};
  const TruthObject parked_van{.row = 6.0, .col = 7.0, .speed_mps = 0.0, .moving = false};
  EXPECT_EQ(fast_count({walker, far_car}), 0);
  EXPECT_EQ(fast_count({{.row = 6.5, .col = 7.0, .speed_mps = 2.5, .moving = true}, far_car}), 1);
  // The nearest *moving* object decides; a standing one nearer is passed over.
  EXPECT_EQ(fast_count({parked_van, far_car}), 1);
  // A frame that lists no objects has no fast ones, whatever the DOG's speed.
  EXPECT_EQ(fast_count({}), 0);
}

TEST(EvaluationTest, RejectsWrongSizesAndNan) {
  Scene s = MakeScene();
  std::vector<uint8_t> predicted(400, 0);
  std::vector<float> scores(399, 0.0f);
  Evaluation evaluation;
  absl::Status status =
      evaluation.Add("g", "m", s.grid, {s.labels, s.heading}, {scores, predicted, {}});
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr("scores: expected 400 cells"));
  std::vector<float> nan_scores(400, std::nanf(""));
  status = evaluation.Add("g", "m", s.grid, {s.labels, s.heading}, {nan_scores, predicted, {}});
  EXPECT_THAT(status.message(), HasSubstr("nan"));
}

}  // namespace
}  // namespace dog::eval
