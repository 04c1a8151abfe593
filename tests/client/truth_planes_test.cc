// Ground-truth objects in a grid's cell coordinates: the centre of cell (r, c) at (r, c), the
// speed |velocity| and the moving flag, as dogctl eval compares them to truth components.
#include "client/dogctl/truth_planes.h"

#include "core/grid/grid.h"
#include "gtest/gtest.h"

namespace dog::dogctl {
namespace {

TEST(TruthObjectsTest, PoseCentreInCellCoordinatesAndSpeed) {
  // Cell (0, 0)'s outer top-left corner at (10, 20) m, 0.5 m cells; rows grow towards -y.
  const GridGeometry geometry{
      .rows = 8, .cols = 8, .cell_size_m = 0.5f, .origin_x_m = 10.0, .origin_y_m = 20.0};
  v1::GroundTruth truth;
  v1::GroundTruthObject* walker = truth.add_objects();
  walker->mutable_pose()->set_x_m(geometry.CellCenterX(2));  // 11.25 m
  walker->mutable_pose()->set_y_m(geometry.CellCenterY(5));  // 17.25 m
  walker->mutable_velocity()->set_vx_mps(0.3f);
  walker->mutable_velocity()->set_vy_mps(0.4f);
  walker->set_moving(true);
  v1::GroundTruthObject* outside = truth.add_objects();  // beyond the grid's left edge
  outside->mutable_pose()->set_x_m(8.0);
  outside->mutable_pose()->set_y_m(20.0);

  const std::vector<eval::TruthObject> objects = TruthObjectsFromProto(truth, geometry);
  ASSERT_EQ(objects.size(), 2u);
  EXPECT_DOUBLE_EQ(objects[0].row, 5.0);
  EXPECT_DOUBLE_EQ(objects[0].col, 2.0);
  EXPECT_NEAR(objects[0].speed_mps, 0.5, 1e-6);
  EXPECT_TRUE(objects[0].moving);
  EXPECT_DOUBLE_EQ(objects[1].row, -0.5);
  EXPECT_DOUBLE_EQ(objects[1].col, -4.5);
  EXPECT_EQ(objects[1].speed_mps, 0.0);
  EXPECT_FALSE(objects[1].moving);
}

}  // namespace
}  // namespace dog::dogctl
