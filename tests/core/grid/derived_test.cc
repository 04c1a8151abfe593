#include "core/grid/derived.h"

#include <cfloat>
#include <cmath>
#include <limits>
#include <vector>

#include "gtest/gtest.h"
#include "tests/util/grid_builder.h"

namespace dog {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

TEST(PignisticOccupancy, KnownValues) {
  EXPECT_FLOAT_EQ(PignisticOccupancy(0.0f, 0.0f), 0.5f);  // unknown
  EXPECT_FLOAT_EQ(PignisticOccupancy(1.0f, 0.0f), 1.0f);
  EXPECT_FLOAT_EQ(PignisticOccupancy(0.0f, 1.0f), 0.0f);
  EXPECT_FLOAT_EQ(PignisticOccupancy(0.6f, 0.1f), 0.75f);
}

TEST(MahalanobisSquared, DiagonalCovariance) {
  // v = (2, 2), Sigma = diag(1, 4): 4/1 + 4/4.
  EXPECT_FLOAT_EQ(MahalanobisSquared(2.0f, 2.0f, 1.0f, 4.0f, 0.0f), 5.0f);
  EXPECT_FLOAT_EQ(MahalanobisSquared(3.0f, 0.0f, 0.25f, 1.0f, 0.0f), 36.0f);
  EXPECT_EQ(MahalanobisSquared(0.0f, 0.0f, 1.0f, 1.0f, 0.0f), 0.0f);
}

TEST(MahalanobisSquared, CorrelatedCovariance) {
  // Sigma = [[2, 1], [1, 2]], det 3, Sigma^-1 = [[2, -1], [-1, 2]] / 3.
  EXPECT_FLOAT_EQ(MahalanobisSquared(1.0f, 1.0f, 2.0f, 2.0f, 1.0f), 2.0f / 3.0f);
  EXPECT_FLOAT_EQ(MahalanobisSquared(1.0f, -1.0f, 2.0f, 2.0f, 1.0f), 2.0f);
  // Sigma = [[4, -1], [-1, 1]], det 3, adj = [[1, 1], [1, 4]]; v = (3, 1): (9 + 6 + 4) / 3.
  EXPECT_FLOAT_EQ(MahalanobisSquared(3.0f, 1.0f, 4.0f, 1.0f, -1.0f), 19.0f / 3.0f);
  // Sigma = [[4, 0.5], [0.5, 1]], v = (3, -4.4): (9 + 13.2 + 77.44) / 3.75.
  EXPECT_FLOAT_EQ(MahalanobisSquared(3.0f, -4.4f, 4.0f, 1.0f, 0.5f), 99.64f / 3.75f);
}

TEST(MahalanobisSquared, SingularCovarianceGivesZero) {
  EXPECT_EQ(MahalanobisSquared(5.0f, 5.0f, 1.0f, 1.0f, 1.0f), 0.0f);    // rho = 1
  EXPECT_EQ(MahalanobisSquared(5.0f, -5.0f, 4.0f, 9.0f, -6.0f), 0.0f);  // rho = -1
  EXPECT_EQ(MahalanobisSquared(5.0f, 5.0f, 0.0f, 1.0f, 0.0f), 0.0f);    // zero variance
  EXPECT_EQ(MahalanobisSquared(5.0f, 5.0f, 1.0f, 0.0f, 0.0f), 0.0f);
  EXPECT_EQ(MahalanobisSquared(5.0f, 5.0f, 0.0f, 0.0f, 0.0f), 0.0f);
}

TEST(MahalanobisSquared, IndefiniteCovarianceGivesZero) {
  EXPECT_EQ(MahalanobisSquared(5.0f, 5.0f, 4.0f, 9.0f, 7.0f), 0.0f);     // det < 0
  EXPECT_EQ(MahalanobisSquared(5.0f, 5.0f, 4.0f, 9.0f, 6.0001f), 0.0f);  // det slightly < 0
  EXPECT_EQ(MahalanobisSquared(5.0f, 5.0f, -1.0f, 1.0f, 0.0f), 0.0f);    // negative variance
  EXPECT_EQ(MahalanobisSquared(5.0f, 5.0f, 1.0f, -1.0f, 0.0f), 0.0f);
  EXPECT_EQ(MahalanobisSquared(5.0f, 5.0f, -1.0f, -1.0f, 0.0f), 0.0f);  // det > 0, not PD
}

TEST(MahalanobisSquared, NanSpreadGivesZero) {
  EXPECT_EQ(MahalanobisSquared(5.0f, 5.0f, kNaN, 1.0f, 0.0f), 0.0f);
  EXPECT_EQ(MahalanobisSquared(5.0f, 5.0f, 1.0f, 1.0f, kNaN), 0.0f);
}

TEST(MahalanobisSquared, NearlySingularButDefiniteIsKept) {
  // rho = 1 - 2^-20: det / (a b) = 1 - rho^2 ~ 1.9e-6, far above kSingularDeterminant.
  const float rho = 1.0f - 0x1p-20f;
  const double one_minus_rho2 = 1.0 - double{rho} * rho;
  // v along the minor axis (1, -1): m^2 = 2 / (1 - rho) exactly for unit variances.
  const float m2 = MahalanobisSquared(1.0f, -1.0f, 1.0f, 1.0f, rho);
  EXPECT_NEAR(m2, (2.0 + 2.0 * rho) / one_minus_rho2, 1e-6 * m2);
}

TEST(MahalanobisSquared, ScaleInvariantOverTheFloatRange) {
  // Tiny and huge variances whose products under/overflow in float.
  EXPECT_NEAR(MahalanobisSquared(1e-15f, 0.0f, 1e-30f, 1e-30f, 0.0f), 1.0f, 1e-5f);
  EXPECT_NEAR(MahalanobisSquared(1e15f, 1e15f, 1e30f, 1e30f, 0.5e30f), 4.0f / 3.0f, 1e-5f);
  EXPECT_NEAR(MahalanobisSquared(1e-15f, 1e-15f, 1e-30f, 1e-30f, 0.5e-30f), 4.0f / 3.0f, 1e-5f);
}

TEST(MahalanobisSquared, SaturatesInsteadOfOverflowing) {
  const float m2 = MahalanobisSquared(1e30f, 0.0f, FLT_TRUE_MIN, FLT_TRUE_MIN, 0.0f);
  EXPECT_EQ(m2, FLT_MAX);
}

TEST(MahalanobisSquared, RotationInvariant) {
  // Rotating v and Sigma together leaves m^2 unchanged: Sigma = R diag(4, 0.25) R^T.
  const double theta = 0.7;
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  const double a = 4 * c * c + 0.25 * s * s;
  const double b = 4 * s * s + 0.25 * c * c;
  const double cov = (4 - 0.25) * c * s;
  const double vx = 2 * c - 1 * s;  // R * (2, 1)
  const double vy = 2 * s + 1 * c;
  // Unrotated: 2^2 / 4 + 1^2 / 0.25 = 5.
  EXPECT_NEAR(
      MahalanobisSquared(static_cast<float>(vx), static_cast<float>(vy), static_cast<float>(a),
                         static_cast<float>(b), static_cast<float>(cov)),
      5.0f, 1e-5f);
}

TEST(NormalizedVelocity, KnownValues) {
  EXPECT_FLOAT_EQ(NormalizedVelocity(3.0f, 4.0f), 1.5f);
  EXPECT_FLOAT_EQ(NormalizedVelocity(-4.4f, 1.0f), -4.4f);
  EXPECT_EQ(NormalizedVelocity(3.0f, 0.0f), 0.0f);
  EXPECT_EQ(NormalizedVelocity(3.0f, -1.0f), 0.0f);
  EXPECT_EQ(NormalizedVelocity(3.0f, kNaN), 0.0f);
}

TEST(DerivedPlanes, MatchTheCellFunctions) {
  const Grid grid = testing::MakeDemoGrid(64, 48, 5);
  std::vector<float> betp(grid.cell_count());
  std::vector<float> distance(grid.cell_count());
  ComputePignisticOccupancy(grid, betp);
  ComputeMahalanobisDistance(grid, distance);
  int dynamic = 0;
  for (std::size_t i = 0; i < grid.cell_count(); ++i) {
    const float o = grid.plane(Channel::kOccMass)[i];
    const float f = grid.plane(Channel::kFreeMass)[i];
    ASSERT_EQ(betp[i], PignisticOccupancy(o, f));
    const float m2 =
        MahalanobisSquared(grid.plane(Channel::kVelX)[i], grid.plane(Channel::kVelY)[i],
                           grid.plane(Channel::kVarVx)[i], grid.plane(Channel::kVarVy)[i],
                           grid.plane(Channel::kCovVxy)[i]);
    ASSERT_EQ(distance[i], std::sqrt(m2));
    dynamic += distance[i] >= 3.0f;
  }
  EXPECT_GT(dynamic, 0);
}

TEST(DerivedPlanesDeathTest, WrongOutputSizeAborts) {
  const Grid grid = *Grid::Create(GridGeometry{.rows = 2, .cols = 2});
  std::vector<float> out(3);
  EXPECT_DEATH(ComputePignisticOccupancy(grid, out), "output span has 3 elements");
  EXPECT_DEATH(ComputeMahalanobisDistance(grid, out), "grid has 4 cells");
}

}  // namespace
}  // namespace dog
