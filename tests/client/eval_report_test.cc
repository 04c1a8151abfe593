// dogctl eval's text table: one row per scenario and method, and a heading error only where an
// object was matched.
#include "client/dogctl/eval_report.h"

#include <vector>

#include "core/eval/evaluation.h"
#include "core/grid/grid.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dog::dogctl {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// A 4 x 4 grid, fully occupied, with a 2 x 2 object moving at 5 m/s along +x in `moving` groups.
void AddFrame(eval::Evaluation& evaluation, const std::string& group, bool moving) {
  Grid g = *Grid::Create(GridGeometry{4, 4, 0.5f, 0, 0});
  std::vector<uint8_t> truth(16, static_cast<uint8_t>(CellLabel::kStatic));
  std::vector<float> heading(16, 0.0f);
  for (float& v : g.plane(Channel::kOccMass)) v = 1.0f;
  for (float& v : g.plane(Channel::kVarVx)) v = 0.1f;
  for (float& v : g.plane(Channel::kVarVy)) v = 0.1f;
  if (moving) {
    for (int r = 0; r < 2; ++r) {
      for (int c = 0; c < 2; ++c) {
        g.at(Channel::kVelX, r, c) = 5.0f;
        truth[r * 4 + c] = static_cast<uint8_t>(CellLabel::kDynamic);
      }
    }
  }
  std::vector<float> scores(16);
  for (int i = 0; i < 16; ++i) scores[i] = truth[i] == 2 ? 0.9f : 0.1f;
  ASSERT_TRUE(evaluation
                  .Add(group, "baseline", g, eval::FrameTruth{truth, heading},
                       eval::MethodOutput{scores, truth, {}})
                  .ok());
}

TEST(EvalTableTest, AGroupWithoutObjectsShowsNoHeadingErrorInsteadOfNan) {
  eval::Evaluation evaluation;
  AddFrame(evaluation, "urban", /*moving=*/true);
  AddFrame(evaluation, "parking", /*moving=*/false);
  EvalRunSettings settings;
  settings.methods.push_back(EvalMethod{"baseline", true, false, "", 3.0f});
  const std::string table = EvalTable(evaluation, settings);
  EXPECT_THAT(table, Not(HasSubstr("nan")));
  std::vector<std::string> rows;
  for (std::size_t start = 0, end; (end = table.find('\n', start)) != std::string::npos;
       start = end + 1) {
    rows.push_back(table.substr(start, end - start));
  }
  ASSERT_EQ(rows.size(), 5u) << table;  // threshold line, header, (all), parking, urban
  EXPECT_THAT(rows[3], HasSubstr("parking"));
  EXPECT_THAT(rows[3], HasSubstr(" -"));
  EXPECT_THAT(rows[4], HasSubstr("urban"));
  EXPECT_THAT(rows[4], HasSubstr("°"));
}

}  // namespace
}  // namespace dog::dogctl
