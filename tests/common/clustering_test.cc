#include "common/partition/clustering.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "common/map/map.h"
#include "tests/support/check_message.h"

namespace dpba {
namespace {

using test_support::CheckRejects;

constexpr double kPi = 3.14159265358979323846;

// Frame k of a closed path: on a circle of radius 3 m, `laps` times round,
// each frame hosting one point seen by the next window - 1 frames and, from
// the second lap on, by the frame one lap earlier (a loop observation).
Map MakeLoopMap(int num_frames, int laps, int window) {
  Map map;
  const int frames_per_lap = num_frames / laps;
  for (int k = 0; k < num_frames; ++k) {
    Frame frame;
    frame.id = 100 + k;
    const double angle = 2.0 * kPi * k / frames_per_lap;
    const Vec3 center(3.0 * std::cos(angle), 3.0 * std::sin(angle),
                      0.05 * (k / frames_per_lap));
    frame.cam_from_world = SE3(Quat::Identity(), -center);
    map.frames.push_back(frame);
    Point point;
    point.id = 1000 + k;
    point.host = frame.id;
    point.inv_dist_host = 0.5;
    map.points.push_back(point);
  }
  for (int k = 0; k < num_frames; ++k) {
    for (int j = k + 1; j < std::min(num_frames, k + window); ++j) {
      map.observations.push_back({1000 + k, 100 + j});
    }
    if (k >= frames_per_lap) {
      map.observations.push_back({1000 + k, 100 + k - frames_per_lap});
    }
  }
  map.RebuildIndex();
  return map;
}

// Two chains of frames along x, far apart in y, without observations
// between them: a graph with two components.
Map MakeTwoChainMap(int first_length, int second_length) {
  Map map;
  const int lengths[2] = {first_length, second_length};
  int id = 0;
  for (int chain = 0; chain < 2; ++chain) {
    for (int k = 0; k < lengths[chain]; ++k, ++id) {
      Frame frame;
      frame.id = id;
      frame.cam_from_world =
          SE3(Quat::Identity(), -Vec3(0.3 * k, 50.0 * chain, 0.0));
      map.frames.push_back(frame);
      Point point;
      point.id = id;
      point.host = id;
      map.points.push_back(point);
      if (k > 0) map.observations.push_back({id - 1, id});
    }
  }
  map.RebuildIndex();
  return map;
}

// Frames 0..num_frames-1, each hosting one point; an edge {i, j} is an
// observation of frame i's point in frame j.
Map MakeGraphMap(int num_frames,
                 const std::vector<std::pair<int, int>>& edges) {
  Map map;
  for (int i = 0; i < num_frames; ++i) {
    Frame frame;
    frame.id = i;
    map.frames.push_back(frame);
    Point point;
    point.id = i;
    point.host = i;
    point.inv_dist_host = 1.0;
    map.points.push_back(point);
  }
  for (const auto& [i, j] : edges) map.observations.push_back({i, j});
  map.RebuildIndex();
  return map;
}

void ExpectValidPartition(const ClusteringResult& result, int num_frames) {
  ASSERT_EQ(static_cast<int>(result.cluster_of_frame.size()), num_frames);
  std::vector<int> sizes(result.num_clusters, 0);
  for (int l : result.cluster_of_frame) {
    ASSERT_GE(l, 0);
    ASSERT_LT(l, result.num_clusters);
    ++sizes[l];
  }
  EXPECT_EQ(sizes, result.cluster_sizes);
  for (int size : sizes) EXPECT_GT(size, 0);
}

TEST(ClusteringOptions, CheckAndEnumNames) {
  ClusteringOptions options;
  std::string why;
  EXPECT_TRUE(options.Check(&why));
  // The messages name the field but not yet the rejected value.
  options.balance_tolerance = 1.0;
  EXPECT_TRUE(CheckRejects(options, "balance_tolerance"));
  options = ClusteringOptions();
  options.max_iterations = 0;
  EXPECT_TRUE(CheckRejects(options, "max_iterations"));
  options = ClusteringOptions();
  options.num_clusters = -1;
  EXPECT_TRUE(CheckRejects(options, "num_clusters"));
  options = ClusteringOptions();
  options.max_copies_per_camera = 1.5;
  options.residuals = ResidualAssignment::kOwner;
  EXPECT_TRUE(CheckRejects(options, "residuals"));
  options.max_copies_per_camera = 0.0;
  EXPECT_TRUE(options.Check(&why));

  ResidualAssignment residuals = ResidualAssignment::kShared;
  EXPECT_TRUE(FromString("owner", &residuals));
  EXPECT_EQ(residuals, ResidualAssignment::kOwner);
  EXPECT_EQ(ToString(ResidualAssignment::kShared), "shared");
  EXPECT_FALSE(FromString("all", &residuals));

  ClusteringStrategy strategy = ClusteringStrategy::kKMeans;
  EXPECT_TRUE(FromString("metis", &strategy));
  EXPECT_EQ(strategy, ClusteringStrategy::kMetis);
  EXPECT_EQ(ToString(strategy), "metis");
  EXPECT_TRUE(FromString(ToString(ClusteringStrategy::kKMeans), &strategy));
  EXPECT_EQ(strategy, ClusteringStrategy::kKMeans);
  EXPECT_FALSE(FromString("spectral", &strategy));
}

TEST(BalanceBounds, FeasibleIntegerBounds) {
  int b_low = 0;
  int b_high = 0;
  BalanceBounds(700, 5, 0.1, &b_low, &b_high);
  EXPECT_EQ(b_low, 126);
  EXPECT_EQ(b_high, 154);
  BalanceBounds(40, 3, 0.1, &b_low, &b_high);
  EXPECT_EQ(b_low, 12);   // floor(12.0)
  EXPECT_EQ(b_high, 15);  // ceil(14.67)
  for (int num_frames = 1; num_frames <= 200; ++num_frames) {
    for (int num_clusters = 1; num_clusters <= num_frames; ++num_clusters) {
      for (double tolerance : {0.0, 0.1, 0.5}) {
        BalanceBounds(num_frames, num_clusters, tolerance, &b_low, &b_high);
        ASSERT_GE(b_low, 1);
        ASSERT_LE(num_clusters * b_low, num_frames);
        ASSERT_GE(num_clusters * b_high, num_frames);
      }
    }
  }
}

TEST(ClusterFrames, KMeansHoldsBalanceBoundsAndIsConnected) {
  const Map map = MakeLoopMap(120, 2, 5);
  const ObservationGraph graph(map);
  for (int num_clusters : {2, 3, 5, 7, 10, 30}) {
    SCOPED_TRACE("L = " + std::to_string(num_clusters));
    ClusteringOptions options;
    options.num_clusters = num_clusters;
    const ClusteringResult result = ClusterFrames(map, options, 1);
    ExpectValidPartition(result, 120);
    EXPECT_TRUE(result.converged);
    EXPECT_EQ(result.num_graph_components, 1);
    const std::vector<int> components = CountClusterComponents(
        graph, result.cluster_of_frame, result.num_clusters);
    if (result.fusions.empty()) {
      EXPECT_TRUE(result.balanced);
      for (int l = 0; l < num_clusters; ++l) {
        EXPECT_GE(result.cluster_sizes[l], result.b_low);
        EXPECT_LE(result.cluster_sizes[l], result.b_high);
      }
    }
    for (int count : components) EXPECT_EQ(count, 1);
    EXPECT_EQ(result.num_disconnected_left, 0);
    EXPECT_GT(result.cut_residuals, 0);
  }
}

TEST(ClusterFrames, NumClustersZeroMeansOnePerWorker) {
  const Map map = MakeLoopMap(60, 2, 4);
  const ClusteringResult result = ClusterFrames(map, ClusteringOptions(), 4);
  EXPECT_EQ(result.num_clusters, 4);
  ExpectValidPartition(result, 60);
  EXPECT_THROW(ClusterFrames(map, ClusteringOptions(), 0),
               std::invalid_argument);
  EXPECT_THROW(ClusterFrames(map, ClusteringOptions(), 61),
               std::invalid_argument);
}

TEST(ClusterFrames, FusionAfterTheBalanceSplitIsReported) {
  // Chains of 4 and 8 frames, 2 clusters: b_low = 5, b_high = 7, so the
  // balanced assignment gives the 4-chain's cluster a piece of the 8-chain.
  // That piece is disconnected from the rest of its cluster and fused back,
  // which breaks the balance (suppl. A: "may result in an infeasible
  // solution"); both are reported.
  const Map map = MakeTwoChainMap(4, 8);
  ClusteringOptions options;
  options.num_clusters = 2;
  const ClusteringResult result = ClusterFrames(map, options, 1);
  ExpectValidPartition(result, 12);
  EXPECT_EQ(result.b_low, 5);
  EXPECT_EQ(result.b_high, 7);
  EXPECT_EQ(result.num_graph_components, 2);
  ASSERT_EQ(result.fusions.size(), 1u);
  EXPECT_EQ(result.fusions[0].from_cluster, result.cluster_of_frame[0]);
  EXPECT_EQ(result.fusions[0].to_cluster, result.cluster_of_frame[4]);
  EXPECT_GE(result.fusions[0].num_frames, 1);
  EXPECT_LE(result.fusions[0].num_frames, 3);
  EXPECT_FALSE(result.balanced);
  EXPECT_EQ(result.num_disconnected_left, 0);
  for (int k = 0; k < 12; ++k) {
    EXPECT_EQ(result.cluster_of_frame[k],
              result.cluster_of_frame[k < 4 ? 0 : 4]);
  }
}

TEST(ClusterFrames, SeparateGraphComponentsStayApart) {
  const Map map = MakeTwoChainMap(10, 10);
  ClusteringOptions options;
  options.num_clusters = 2;
  const ClusteringResult result = ClusterFrames(map, options, 1);
  ExpectValidPartition(result, 20);
  EXPECT_TRUE(result.balanced);
  EXPECT_TRUE(result.fusions.empty());
  EXPECT_EQ(result.num_disconnected_left, 0);
  for (int k = 1; k < 10; ++k) {
    EXPECT_EQ(result.cluster_of_frame[k], result.cluster_of_frame[0]);
    EXPECT_EQ(result.cluster_of_frame[10 + k], result.cluster_of_frame[10]);
  }
  EXPECT_NE(result.cluster_of_frame[0], result.cluster_of_frame[10]);
}

TEST(ClusterFrames, DeterministicForAFixedSeed) {
  const Map map = MakeLoopMap(150, 3, 5);
  for (ClusteringStrategy strategy :
       {ClusteringStrategy::kKMeans, ClusteringStrategy::kMetis}) {
    ClusteringOptions options;
    options.strategy = strategy;
    options.num_clusters = 6;
    options.seed = 7;
    const ClusteringResult first = ClusterFrames(map, options, 1);
    const ClusteringResult second = ClusterFrames(map, options, 1);
    EXPECT_EQ(first.cluster_of_frame, second.cluster_of_frame)
        << ToString(strategy);
    EXPECT_EQ(first.objective, second.objective);
  }
}

TEST(ClusterFrames, KMeansBeatsItsOwnInitialisationOnTheObjective) {
  // With one iteration the result is the balanced assignment to the
  // k-means++ medoids; iterating to the fixed point must not be worse.
  const Map map = MakeLoopMap(120, 2, 5);
  ClusteringOptions options;
  options.num_clusters = 5;
  options.max_iterations = 1;
  const ClusteringResult one_step = ClusterFrames(map, options, 1);
  EXPECT_EQ(one_step.num_iterations, 1);
  options.max_iterations = 100;
  const ClusteringResult converged = ClusterFrames(map, options, 1);
  EXPECT_TRUE(converged.converged);
  EXPECT_GT(converged.num_iterations, 1);
  EXPECT_LE(converged.objective, one_step.objective);
}

TEST(ClusterFrames, MetisGivesAValidConnectedPartition) {
  const Map map = MakeLoopMap(120, 2, 5);
  const ObservationGraph graph(map);
  for (int num_clusters : {1, 3, 5, 10}) {
    SCOPED_TRACE("L = " + std::to_string(num_clusters));
    ClusteringOptions options;
    options.strategy = ClusteringStrategy::kMetis;
    options.num_clusters = num_clusters;
    const ClusteringResult result = ClusterFrames(map, options, 1);
    ExpectValidPartition(result, 120);
    EXPECT_EQ(result.num_iterations, 0);
    for (int count :
         CountClusterComponents(graph, result.cluster_of_frame, num_clusters)) {
      EXPECT_EQ(count, 1);
    }
    EXPECT_EQ(result.cut_residuals == 0, num_clusters == 1);
  }
}

TEST(FuseDisconnectedComponents, SmallestComponentJoinsItsNeighbour) {
  // A path 0-1-2-3-4-5 with clusters {0, 1, 4} and {2, 3, 5}: both have a
  // stray single frame; the tie goes to cluster 0, whose frame 4 joins
  // cluster 1, which is then connected too.
  const ObservationGraph graph(
      MakeGraphMap(6, {{0, 1}, {1, 2}, {2, 3}, {3, 4}, {4, 5}}));
  std::vector<int> cluster_of_frame = {0, 0, 1, 1, 0, 1};
  EXPECT_EQ(CountClusterComponents(graph, cluster_of_frame, 2),
            (std::vector<int>{2, 2}));
  const std::vector<ComponentFusion> fusions =
      FuseDisconnectedComponents(graph, 2, &cluster_of_frame);
  ASSERT_EQ(fusions.size(), 1u);
  EXPECT_EQ(fusions[0].from_cluster, 0);
  EXPECT_EQ(fusions[0].to_cluster, 1);
  EXPECT_EQ(fusions[0].num_frames, 1);
  EXPECT_EQ(cluster_of_frame, (std::vector<int>{0, 0, 1, 1, 1, 1}));
  EXPECT_EQ(CountClusterComponents(graph, cluster_of_frame, 2),
            (std::vector<int>{1, 1}));
}

TEST(FuseDisconnectedComponents, WholeGraphComponentsStay) {
  // Frames 0-1 and 2 (no edges): cluster 0 = {0, 2} cannot be connected.
  const ObservationGraph graph(MakeGraphMap(3, {{0, 1}}));
  std::vector<int> cluster_of_frame = {0, 1, 0};
  EXPECT_TRUE(FuseDisconnectedComponents(graph, 2, &cluster_of_frame).empty());
  EXPECT_EQ(cluster_of_frame, (std::vector<int>{0, 1, 0}));
}

}  // namespace
}  // namespace dpba
