#include "core/engine/cuda/algorithm_ranking.h"

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dog::engine::cuda {
namespace {

using ::testing::ElementsAre;
using ::testing::IsEmpty;

// cuDNN 9 lists IMPLICIT_PRECOMP_GEMM (1) twice, once per math type; that must not drop it.
TEST(RankAlgorithmsTest, AnAlgorithmListedOncePerMathTypeCountsOncePerProbe) {
  const std::vector<AlgorithmProbe> probes = {
      {1, {{1, 0.31}, {0, 0.33}, {1, 0.41}}},
      {16, {{1, 0.35}, {1, 0.98}, {0, 1.32}}},
  };
  EXPECT_THAT(RankAlgorithms(probes), ElementsAre(1, 0));
}

TEST(RankAlgorithmsTest, RanksBySummedPerFrameTimeOfTheFastestEntry) {
  // Per frame: algo 0 = 1.0 + 0.5, algo 2 = 0.5 + 1.25, algo 1 = 2.0 + 0.1.
  const std::vector<AlgorithmProbe> probes = {
      {1, {{0, 1.0}, {2, 0.5}, {1, 2.0}, {2, 3.0}}},
      {4, {{0, 2.0}, {2, 5.0}, {1, 0.4}}},
  };
  EXPECT_THAT(RankAlgorithms(probes), ElementsAre(0, 2, 1));
}

TEST(RankAlgorithmsTest, LeavesOutAnAlgorithmMissingAtAnyProbe) {
  const std::vector<AlgorithmProbe> probes = {
      {1, {{5, 0.01}, {0, 1.0}}},
      {16, {{0, 9.0}}},
  };
  EXPECT_THAT(RankAlgorithms(probes), ElementsAre(0));
  EXPECT_THAT(RankAlgorithms({{1, {}}, {2, {{0, 1.0}}}}), IsEmpty());
}

TEST(RankAlgorithmsTest, TiesKeepTheLowerAlgorithmFirst) {
  EXPECT_THAT(RankAlgorithms({{1, {{7, 1.0}, {1, 1.0}}}}), ElementsAre(1, 7));
}

}  // namespace
}  // namespace dog::engine::cuda
