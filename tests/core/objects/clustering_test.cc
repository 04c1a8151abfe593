#include "core/objects/clustering.h"

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "core/objects/objects.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dog {
namespace {

using objects_internal::ConnectedComponentClusters;
using objects_internal::ConnectedComponentsFastPath;
using objects_internal::DbscanClusters;
using ::testing::HasSubstr;

constexpr uint8_t kStatic = static_cast<uint8_t>(CellLabel::kStatic);
constexpr uint8_t kDynamic = static_cast<uint8_t>(CellLabel::kDynamic);

GridGeometry Geometry(int rows, int cols) {
  return {.rows = rows, .cols = cols, .cell_size_m = 0.15f};
}

struct Plane {
  GridGeometry geometry;
  std::vector<uint8_t> labels;

  Plane(int rows, int cols) : geometry(Geometry(rows, cols)), labels(geometry.cell_count(), 0) {}
  int Index(int r, int c) const { return r * geometry.cols + c; }
  void Set(int r, int c, uint8_t label = kDynamic) { labels[Index(r, c)] = label; }
  void Box(int r0, int c0, int h, int w, uint8_t label = kDynamic) {
    for (int r = r0; r < r0 + h; ++r) {
      for (int c = c0; c < c0 + w; ++c) Set(r, c, label);
    }
  }
};

// The dense ids, after checking that the sparse form (what the servers use) holds exactly the
// dynamic cells, ascending, with the dense plane's ids.
std::vector<uint32_t> Cluster(const Plane& p, const ClusterParams& params) {
  absl::StatusOr<std::vector<uint32_t>> ids = ClusterDynamicCells(p.geometry, p.labels, params);
  EXPECT_TRUE(ids.ok()) << ids.status();
  if (!ids.ok()) return {};
  absl::StatusOr<DynamicCellClusters> sparse =
      ClusterDynamicCellsSparse(p.geometry, p.labels, params);
  EXPECT_TRUE(sparse.ok()) << sparse.status();
  if (!sparse.ok()) return {};
  std::vector<int> dynamic_cells;
  for (int i = 0; i < static_cast<int>(p.labels.size()); ++i) {
    if (p.labels[i] == kDynamic) dynamic_cells.push_back(i);
  }
  EXPECT_EQ(sparse->cells, dynamic_cells);
  EXPECT_EQ(sparse->ids.size(), sparse->cells.size());
  EXPECT_EQ(objects_internal::ToDense(*sparse, p.labels.size()), *ids)
      << "eps " << params.eps_cells << " min_pts " << params.min_pts;
  return *ids;
}

TEST(ClusteringTest, TwoSeparatedBlobsAreTwoClusters) {
  Plane p(16, 16);
  p.Box(1, 1, 3, 3);
  p.Box(10, 10, 3, 4);
  p.Box(5, 5, 2, 2, kStatic);                        // static cells never cluster
  const std::vector<uint32_t> ids = Cluster(p, {});  // eps 2, min_pts 3 (DBSCAN path)
  for (int r = 0; r < 16; ++r) {
    for (int c = 0; c < 16; ++c) {
      const bool in_a = r >= 1 && r < 4 && c >= 1 && c < 4;
      const bool in_b = r >= 10 && r < 13 && c >= 10 && c < 14;
      EXPECT_EQ(ids[p.Index(r, c)], in_a ? 1u : (in_b ? 2u : 0u)) << r << "," << c;
    }
  }
}

TEST(ClusteringTest, IdsFollowFirstCellInRowMajorOrder) {
  Plane p(12, 14);
  p.Box(8, 0, 3, 3);   // bottom-left: first cell (8, 0)
  p.Box(0, 10, 3, 3);  // top-right: first cell (0, 10) comes first
  for (const ClusterParams& params : {ClusterParams{}, ClusterParams{1.5f, 1}}) {
    const std::vector<uint32_t> ids = Cluster(p, params);
    EXPECT_EQ(ids[p.Index(0, 10)], 1u);
    EXPECT_EQ(ids[p.Index(8, 0)], 2u);
  }
}

TEST(ClusteringTest, CellsFartherThanEpsApartAreSeparate) {
  Plane p(12, 8);
  p.Set(0, 0);
  p.Set(0, 2);  // distance 2: within eps = 2
  p.Set(4, 0);
  p.Set(4, 3);  // distance 3
  p.Set(8, 0);
  p.Set(9, 2);  // distance sqrt(5) ~ 2.24
  const ClusterParams params{.eps_cells = 2.0f, .min_pts = 1};
  std::vector<uint32_t> ids = Cluster(p, params);
  EXPECT_EQ(ids[p.Index(0, 0)], 1u);
  EXPECT_EQ(ids[p.Index(0, 2)], 1u);
  EXPECT_EQ(ids[p.Index(4, 0)], 2u);
  EXPECT_EQ(ids[p.Index(4, 3)], 3u);
  EXPECT_EQ(ids[p.Index(8, 0)], 4u);
  EXPECT_EQ(ids[p.Index(9, 2)], 5u);
  ids = Cluster(p, {.eps_cells = 2.25f, .min_pts = 1});  // now sqrt(5) is within eps
  EXPECT_EQ(ids[p.Index(8, 0)], ids[p.Index(9, 2)]);
  EXPECT_NE(ids[p.Index(4, 0)], ids[p.Index(4, 3)]);
}

TEST(ClusteringTest, MinPtsTurnsSparseCellsIntoNoiseAndKeepsBorders) {
  Plane p(10, 10);
  p.Box(1, 1, 3, 3);
  p.Set(0, 4);  // border: only (1, 3) within 1.5, so 2 cells < 3, but (1, 3) is core
  p.Set(7, 7);  // isolated
  p.Set(5, 0);
  p.Set(5, 1);  // a pair: 2 cells each < 3
  const std::vector<uint32_t> ids = Cluster(p, {.eps_cells = 1.5f, .min_pts = 3});
  EXPECT_EQ(ids[p.Index(0, 4)], 1u);
  EXPECT_EQ(ids[p.Index(2, 2)], 1u);
  EXPECT_EQ(ids[p.Index(7, 7)], 0u);
  EXPECT_EQ(ids[p.Index(5, 0)], 0u);
  EXPECT_EQ(ids[p.Index(5, 1)], 0u);
  // With min_pts 2 the pair is a cluster, the isolated cell still noise.
  const std::vector<uint32_t> ids2 = Cluster(p, {.eps_cells = 1.5f, .min_pts = 2});
  EXPECT_EQ(ids2[p.Index(5, 0)], 2u);
  EXPECT_EQ(ids2[p.Index(5, 1)], 2u);
  EXPECT_EQ(ids2[p.Index(7, 7)], 0u);
}

TEST(ClusteringTest, BorderCellBetweenTwoClustersJoinsTheEarlierSeed) {
  Plane p(6, 6);
  p.Box(0, 0, 2, 2);  // cluster A, seed (0, 0)
  p.Box(0, 3, 2, 2);  // cluster B, seed (0, 3)
  p.Set(2, 2);        // within 1.5 of (1, 1) and (1, 3); 3 cells < min_pts 4: border
  const std::vector<uint32_t> ids = Cluster(p, {.eps_cells = 1.5f, .min_pts = 4});
  EXPECT_EQ(ids[p.Index(0, 0)], 1u);
  EXPECT_EQ(ids[p.Index(0, 3)], 2u);
  EXPECT_EQ(ids[p.Index(2, 2)], 1u);
}

// The float just below and just above sqrt(2) (squares evaluated exactly in double).
std::pair<float, float> FloatsAroundSqrt2() {
  float below = std::sqrt(2.0f);
  while (static_cast<double>(below) * below >= 2.0) below = std::nextafter(below, 0.0f);
  const float above = std::nextafter(below, 2.0f);
  return {below, above};
}

TEST(ClusteringTest, FastPathConditionIsExact) {
  const auto [below, above] = FloatsAroundSqrt2();
  ASSERT_GE(static_cast<double>(above) * above, 2.0);
  struct Case {
    float eps;
    int min_pts;
    int connectivity;  // 0: no fast path
  };
  const Case cases[] = {
      {0.99f, 1, 0}, {1.0f, 1, 4},   {1.2f, 2, 4}, {below, 1, 4}, {above, 1, 8},
      {1.5f, 2, 8},  {1.999f, 1, 8}, {2.0f, 1, 0}, {1.5f, 3, 0},  {1.0f, 3, 0},
  };
  for (const Case& c : cases) {
    const auto path = ConnectedComponentsFastPath({.eps_cells = c.eps, .min_pts = c.min_pts});
    EXPECT_EQ(path.has_value() ? path->connectivity : 0, c.connectivity)
        << "eps " << c.eps << " min_pts " << c.min_pts;
    if (path) EXPECT_EQ(path->min_component, c.min_pts);
  }
  EXPECT_EQ(objects_internal::NeighbourhoodOffsets(below).size(), 5u);
  EXPECT_EQ(objects_internal::NeighbourhoodOffsets(above).size(), 9u);
  EXPECT_EQ(objects_internal::NeighbourhoodOffsets(2.0f).size(), 13u);
  EXPECT_EQ(objects_internal::NeighbourhoodOffsets(0.5f).size(), 1u);
}

Plane RandomPlane(int rows, int cols, double dynamic_fraction, uint32_t seed) {
  Plane p(rows, cols);
  std::mt19937 rng(seed);
  for (uint8_t& l : p.labels) {
    const double u = static_cast<double>(rng()) / 4294967296.0;
    l = u < dynamic_fraction ? kDynamic : (u < dynamic_fraction + 0.1 ? kStatic : 0);
  }
  return p;
}

TEST(ClusteringTest, FastPathEqualsDbscanOnRandomPlanes) {
  const auto [below, above] = FloatsAroundSqrt2();
  int compared = 0;
  for (const double fraction : {0.05, 0.2, 0.45, 0.7, 1.0}) {
    for (uint32_t seed = 1; seed <= 4; ++seed) {
      const Plane p =
          RandomPlane(37, 53, fraction, seed * 7919 + static_cast<uint32_t>(fraction * 100));
      for (const int min_pts : {1, 2}) {
        for (const float eps : {1.0f, 1.2f, below, above, 1.5f, 1.99f}) {
          const ClusterParams params{.eps_cells = eps, .min_pts = min_pts};
          const auto path = ConnectedComponentsFastPath(params);
          ASSERT_TRUE(path.has_value());
          const std::vector<uint32_t> dbscan = DbscanClusters(p.geometry, p.labels, params);
          const std::vector<uint32_t> cc = ConnectedComponentClusters(p.geometry, p.labels, *path);
          ASSERT_EQ(cc, dbscan) << "fraction " << fraction << " seed " << seed << " eps " << eps
                                << " min_pts " << min_pts;
          ASSERT_EQ(Cluster(p, params), dbscan);
          ++compared;
        }
      }
    }
  }
  EXPECT_EQ(compared, 5 * 4 * 2 * 6);
}

// Textbook DBSCAN (Ester et al. 1996, in the common formulation where a border point keeps the
// first cluster that reaches it) over all dynamic cells with brute-force O(N^2) region queries,
// visiting points in row-major order; ids renumbered by first cell.
std::vector<uint32_t> ReferenceDbscan(const Plane& p, const ClusterParams& params) {
  std::vector<int> points;
  for (int i = 0; i < static_cast<int>(p.labels.size()); ++i) {
    if (p.labels[i] == kDynamic) points.push_back(i);
  }
  const double eps2 = static_cast<double>(params.eps_cells) * params.eps_cells;
  const int cols = p.geometry.cols;
  auto region = [&](int a) {
    std::vector<int> out;
    for (int b : points) {
      const int dr = a / cols - b / cols;
      const int dc = a % cols - b % cols;
      if (dr * dr + dc * dc <= eps2) out.push_back(b);
    }
    return out;
  };
  constexpr uint32_t kUndefined = std::numeric_limits<uint32_t>::max();
  constexpr uint32_t kNoise = kUndefined - 1;
  std::vector<uint32_t> ids(p.labels.size(), kUndefined);
  uint32_t cluster = 0;
  for (int point : points) {
    if (ids[point] != kUndefined) continue;
    std::vector<int> seeds = region(point);
    if (static_cast<int>(seeds.size()) < params.min_pts) {
      ids[point] = kNoise;
      continue;
    }
    ids[point] = ++cluster;
    for (std::size_t k = 0; k < seeds.size(); ++k) {
      const int q = seeds[k];
      if (ids[q] == kNoise) ids[q] = cluster;
      if (ids[q] != kUndefined) continue;
      ids[q] = cluster;
      const std::vector<int> result = region(q);
      if (static_cast<int>(result.size()) >= params.min_pts) {
        seeds.insert(seeds.end(), result.begin(), result.end());
      }
    }
  }
  for (uint32_t& id : ids) {
    if (id == kUndefined || id == kNoise) id = 0;
  }
  objects_internal::RelabelByFirstCell(ids, cluster);
  return ids;
}

TEST(ClusteringTest, DbscanEqualsTextbookDbscan) {
  int nontrivial = 0;
  // 0.01: most 32-cell blocks hold no dynamic cell (the scans skip such blocks).
  for (const double fraction : {0.01, 0.05, 0.15, 0.3, 0.6}) {
    for (uint32_t seed = 1; seed <= 3; ++seed) {
      const Plane p =
          RandomPlane(23, 31, fraction, seed * 104729 + static_cast<uint32_t>(fraction * 1000));
      for (const int min_pts : {1, 2, 3, 4, 6}) {
        for (const float eps : {0.5f, 1.0f, 1.5f, 2.0f, 2.5f, 3.2f}) {
          const ClusterParams params{.eps_cells = eps, .min_pts = min_pts};
          const std::vector<uint32_t> expected = ReferenceDbscan(p, params);
          ASSERT_EQ(DbscanClusters(p.geometry, p.labels, params), expected)
              << "fraction " << fraction << " seed " << seed << " eps " << eps << " min_pts "
              << min_pts;
          ASSERT_EQ(Cluster(p, params), expected);
          uint32_t max_id = 0;
          for (uint32_t id : expected) max_id = std::max(max_id, id);
          nontrivial += max_id > 1;
        }
      }
    }
  }
  EXPECT_GT(nontrivial, 100);  // the cases exercise multi-cluster planes
}

TEST(ClusteringTest, RejectsBadInputNamingTheField) {
  const Plane p(4, 5);
  for (float eps : {0.0f, -1.0f, std::numeric_limits<float>::quiet_NaN(),
                    kMaxClusterEpsCells * 1.01f, std::numeric_limits<float>::infinity()}) {
    absl::StatusOr<std::vector<uint32_t>> r =
        ClusterDynamicCells(p.geometry, p.labels, {.eps_cells = eps});
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << eps;
    EXPECT_THAT(r.status().message(), HasSubstr("eps_cells"));
  }
  absl::StatusOr<std::vector<uint32_t>> r =
      ClusterDynamicCells(p.geometry, p.labels, {.min_pts = 0});
  EXPECT_THAT(r.status().message(), HasSubstr("min_pts"));
  const std::vector<uint8_t> short_labels(19);
  r = ClusterDynamicCells(p.geometry, short_labels, {});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(r.status().message(), HasSubstr("labels"));
  r = ClusterDynamicCells(Geometry(0, 5), {}, {});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(ClusterDynamicCells(p.geometry, p.labels, {.eps_cells = kMaxClusterEpsCells}).ok());
  // The sparse form refuses the same inputs with the same messages.
  EXPECT_THAT(
      ClusterDynamicCellsSparse(p.geometry, p.labels, {.eps_cells = -1.0f}).status().message(),
      HasSubstr("eps_cells"));
  EXPECT_THAT(ClusterDynamicCellsSparse(p.geometry, p.labels, {.min_pts = 0}).status().message(),
              HasSubstr("min_pts"));
  EXPECT_THAT(ClusterDynamicCellsSparse(p.geometry, short_labels, {}).status().message(),
              HasSubstr("labels"));
  EXPECT_EQ(ClusterDynamicCellsSparse(Geometry(0, 5), {}, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(ClusteringTest, FullGridOfDynamicCellsIsOneCluster) {
  Plane p(40, 30);
  p.Box(0, 0, 40, 30);
  for (const ClusterParams& params :
       {ClusterParams{}, ClusterParams{1.0f, 1}, ClusterParams{kMaxClusterEpsCells, 40}}) {
    const std::vector<uint32_t> ids = Cluster(p, params);
    EXPECT_EQ(ids, std::vector<uint32_t>(p.labels.size(), 1u));
  }
}

}  // namespace
}  // namespace dog
