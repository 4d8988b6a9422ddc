#include "common/partition/decomposition.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <initializer_list>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "common/geometry/image.h"
#include "common/map/map.h"
#include "common/partition/clustering.h"
#include "common/photometric/photometric_problem.h"
#include "common/photometric/photometric_residual.h"
#include "common/stages/pba.h"
#include "tests/support/tiny_scene.h"

namespace dpba {
namespace {

using test_support::MakeTinyScene;
using test_support::TinyScene;

// The copies' weights 1/n sum to 1 up to the rounding of n additions.
constexpr double kWeightSumTol = 4e-16;
// Σ_l (weighted local cost) against eq. (1): the same terms summed in a
// different grouping.
constexpr double kCostSumRelTol = 1e-12;

// The paper's Fig. 4 by hand (frames 0-3 are the figure's 1-4, frame 4 an
// extra frame without points in F^2): F^1 = {0, 1}, F^2 = {2, 3, 4}.
//   q0 in 0 -> {1}      q1 in 1 -> {2}      q2 in 2 -> {3, 1}
//   q3 in 3 -> {2}      q4 in 1 -> {0}      q5 in 0, never observed
ProblemStructure Figure4Structure() {
  ProblemStructure structure;
  structure.num_frames = 5;
  structure.point_hosts = {0, 1, 2, 3, 1, 0};
  structure.observations = {{0, 0, 1, 1.0}, {1, 1, 2, 1.0}, {1, 4, 0, 1.0},
                            {2, 2, 3, 1.0}, {2, 2, 1, 1.0}, {3, 3, 2, 1.0}};
  return structure;
}

// 12 frames in 3 clusters of 4, two points per frame, each seen by every
// other frame: without a bound every scope holds every frame (3 copies per
// camera), as on a densely co-visible real map.
ProblemStructure CoVisibleStructure() {
  ProblemStructure structure;
  structure.num_frames = 12;
  for (int64_t i = 0; i < 12; ++i) {
    for (int k = 0; k < 2; ++k) {
      const auto q = static_cast<int64_t>(structure.point_hosts.size());
      structure.point_hosts.push_back(i);
      for (int64_t j = 0; j < 12; ++j) {
        if (j != i) structure.observations.push_back({i, q, j, 1.0});
      }
    }
  }
  return structure;
}

const std::vector<int> kCoVisibleClusters = {0, 0, 0, 0, 1, 1,
                                             1, 1, 2, 2, 2, 2};

int64_t NumCopies(const Decomposition& d) {
  int64_t copies = 0;
  for (const ClusterScope& scope : d.clusters) copies += scope.frames.size();
  return copies;
}

TEST(Decompose, CopiesBoundCutsTheScopesOfACoVisibleMap) {
  const ProblemStructure structure = CoVisibleStructure();
  const Decomposition unbounded = Decompose(structure, kCoVisibleClusters, 3);
  EXPECT_EQ(NumCopies(unbounded), 36);
  EXPECT_EQ(unbounded.num_dropped_observations, 0);
  // A bound above the scopes' copies changes nothing.
  const Decomposition loose = Decompose(structure, kCoVisibleClusters, 3, 3.0);
  EXPECT_EQ(NumCopies(loose), 36);
  EXPECT_EQ(loose.copies_of_observation, unbounded.copies_of_observation);

  const Decomposition bounded =
      Decompose(structure, kCoVisibleClusters, 3, 1.6);
  EXPECT_LE(NumCopies(bounded), 19);  // 1.6 x 12
  EXPECT_GE(NumCopies(bounded), 18);
  size_t min_scope = 12, max_scope = 0;
  for (const ClusterScope& scope : bounded.clusters) {
    min_scope = std::min(min_scope, scope.frames.size());
    max_scope = std::max(max_scope, scope.frames.size());
    // Every cluster keeps its own frames.
    for (int64_t i = 0; i < 12; ++i) {
      if (kCoVisibleClusters[i] != scope.cluster) continue;
      EXPECT_TRUE(
          std::binary_search(scope.frames.begin(), scope.frames.end(), i));
    }
  }
  EXPECT_LE(max_scope - min_scope, 1u);  // equal reaches leave in turn
  // The kept copies of each residual weigh 1; the rest are counted.
  std::vector<double> weight_sum(structure.observations.size(), 0.0);
  for (const ClusterScope& scope : bounded.clusters) {
    for (size_t k = 0; k < scope.observations.size(); ++k) {
      weight_sum[scope.observations[k]] += scope.weights[k];
    }
  }
  int64_t dropped = 0;
  for (size_t n = 0; n < weight_sum.size(); ++n) {
    if (bounded.copies_of_observation[n] == 0) {
      ++dropped;
      EXPECT_EQ(weight_sum[n], 0.0);
    } else {
      EXPECT_NEAR(weight_sum[n], 1.0, kWeightSumTol);
    }
  }
  EXPECT_EQ(bounded.num_dropped_observations, dropped);
  EXPECT_LT(dropped, static_cast<int64_t>(structure.observations.size()) / 2);

  // At one copy per camera only the residuals inside a cluster are left.
  const Decomposition own = Decompose(structure, kCoVisibleClusters, 3, 1.0);
  EXPECT_EQ(NumCopies(own), 12);
  int64_t across = 0;
  for (const PhotometricObservation& obs : structure.observations) {
    across += kCoVisibleClusters[obs.host] != kCoVisibleClusters[obs.target];
  }
  EXPECT_EQ(own.num_dropped_observations, across);
  EXPECT_THROW(Decompose(structure, kCoVisibleClusters, 3, 0.5),
               std::invalid_argument);
}

TEST(Decompose, Figure4ScopesCopiesAndMultiplicities) {
  const Decomposition d = Decompose(Figure4Structure(), {0, 0, 1, 1, 1}, 2);
  ASSERT_EQ(d.clusters.size(), 2u);
  const ClusterScope& c1 = d.clusters[0];
  const ClusterScope& c2 = d.clusters[1];

  // Eq. (4): C^1 = F^1 ∪ {1, 2, 0}, C^2 = F^2 ∪ {3, 1, 2}.
  EXPECT_EQ(c1.frames, (std::vector<int64_t>{0, 1, 2}));
  EXPECT_EQ(c2.frames, (std::vector<int64_t>{1, 2, 3, 4}));
  EXPECT_EQ(d.copies_of_frame, (std::vector<int>{1, 2, 2, 1, 1}));
  EXPECT_EQ(c1.frame_is_shared, (std::vector<bool>{false, true, true}));
  EXPECT_EQ(c2.frame_is_shared, (std::vector<bool>{true, true, false, false}));
  EXPECT_EQ(c1.frame_in_partition, (std::vector<bool>{true, true, false}));
  EXPECT_EQ(c2.frame_in_partition,
            (std::vector<bool>{false, true, true, true}));

  // Eq. (5): cluster 1 has P_0 = {q0}, P_1 = {q1, q4} and, in the pure
  // target frame 2, P_2^1 = {q2} (Q_q2 ∩ C^1 = {1}); q3's host is not in
  // C^1. Cluster 2 has P_1^2 = {q1} (q4's only target 0 is not in C^2),
  // P_2 = {q2}, P_3 = {q3}. q5 has no observation: in no cluster.
  EXPECT_EQ(c1.points, (std::vector<int64_t>{0, 1, 2, 4}));
  EXPECT_EQ(c2.points, (std::vector<int64_t>{1, 2, 3}));
  EXPECT_EQ(c1.point_is_owned, (std::vector<bool>{true, true, false, true}));
  EXPECT_EQ(c2.point_is_owned, (std::vector<bool>{false, true, true}));
  EXPECT_EQ(d.owner_of_point, (std::vector<int>{0, 0, 1, 1, 0, 0}));

  // Residuals and eq. (6): (1,q1,2) and (2,q2,1) are in both clusters.
  EXPECT_EQ(c1.observations, (std::vector<int64_t>{0, 1, 2, 4}));
  EXPECT_EQ(c2.observations, (std::vector<int64_t>{1, 3, 4, 5}));
  EXPECT_EQ(d.copies_of_observation, (std::vector<int>{1, 2, 1, 1, 2, 1}));
  EXPECT_EQ(c1.weights, (std::vector<double>{1.0, 0.5, 1.0, 0.5}));
  EXPECT_EQ(c2.weights, (std::vector<double>{0.5, 1.0, 0.5, 1.0}));

  // Images: the targets and hosts of local residuals; frame 4 is in none.
  EXPECT_EQ(c1.frame_needs_image, (std::vector<bool>{true, true, true}));
  EXPECT_EQ(c2.frame_needs_image, (std::vector<bool>{true, true, true, false}));
  // κ = 2 |residuals| / |C^l|.
  EXPECT_DOUBLE_EQ(c1.kappa, 8.0 / 3.0);
  EXPECT_DOUBLE_EQ(c2.kappa, 2.0);
}

TEST(Decompose, RejectsInconsistentInput) {
  const ProblemStructure structure = Figure4Structure();
  EXPECT_THROW(Decompose(structure, {0, 0, 1, 1}, 2), std::invalid_argument);
  EXPECT_THROW(Decompose(structure, {0, 0, 1, 1, 2}, 2), std::invalid_argument);
  ProblemStructure wrong_host = structure;
  wrong_host.observations[0].host = 1;
  EXPECT_THROW(Decompose(wrong_host, {0, 0, 1, 1, 1}, 2),
               std::invalid_argument);
  // The copies bound moves residuals between the clusters that share them.
  EXPECT_THROW(
      Decompose(structure, {0, 0, 1, 1, 1}, 2, 1.5, ResidualAssignment::kOwner),
      std::invalid_argument);
}

class DecomposeTinyScene : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new TinyScene(MakeTinyScene(3));
    central_ = new PhotometricProblemData(
        MakeCentralProblemData(scene_->synthetic.map, scene_->images));
  }
  static void TearDownTestSuite() {
    delete central_;
    delete scene_;
  }

  static ClusteringResult Cluster(ClusteringStrategy strategy,
                                  int num_clusters) {
    ClusteringOptions options;
    options.strategy = strategy;
    options.num_clusters = num_clusters;
    return ClusterFrames(scene_->synthetic.map, options, 1);
  }

  // (strategy, L, assignment): both strategies at each of `shared_counts`
  // with shared residuals, then `owner` at L = owner_count with each.
  using Case = std::tuple<ClusteringStrategy, int, ResidualAssignment>;
  static std::vector<Case> Cases(std::initializer_list<int> shared_counts,
                                 int owner_count) {
    std::vector<Case> cases;
    for (ClusteringStrategy strategy :
         {ClusteringStrategy::kKMeans, ClusteringStrategy::kMetis}) {
      for (int num_clusters : shared_counts) {
        cases.emplace_back(strategy, num_clusters, ResidualAssignment::kShared);
      }
      cases.emplace_back(strategy, owner_count, ResidualAssignment::kOwner);
    }
    return cases;
  }

  static TinyScene* scene_;
  static PhotometricProblemData* central_;
};

TinyScene* DecomposeTinyScene::scene_ = nullptr;
PhotometricProblemData* DecomposeTinyScene::central_ = nullptr;

TEST_F(DecomposeTinyScene, MapStructureMatchesTheCentralProblem) {
  const ProblemStructure structure =
      MakeProblemStructure(ObservationGraph(scene_->synthetic.map));
  EXPECT_EQ(structure.num_frames,
            static_cast<int64_t>(central_->frames.size()));
  EXPECT_EQ(structure.point_hosts, central_->point_hosts);
  ASSERT_EQ(structure.observations.size(), central_->observations.size());
  for (size_t n = 0; n < structure.observations.size(); ++n) {
    EXPECT_EQ(structure.observations[n].host, central_->observations[n].host);
    EXPECT_EQ(structure.observations[n].point, central_->observations[n].point);
    EXPECT_EQ(structure.observations[n].target,
              central_->observations[n].target);
  }
}

// With either assignment; with kOwner each residual is in one cluster, its
// point's owner, with weight 1, and a cluster holds only its own points.
TEST_F(DecomposeTinyScene, EveryResidualsCopiesWeighOne) {
  for (const auto& [strategy, num_clusters, residuals] :
       Cases({2, 3, 5, 8}, 5)) {
    SCOPED_TRACE(ToString(strategy) + " L = " + std::to_string(num_clusters) +
                 " " + ToString(residuals));
    const ClusteringResult clustering = Cluster(strategy, num_clusters);
    const Decomposition d = Decompose(*central_, clustering.cluster_of_frame,
                                      num_clusters, 0.0, residuals);
    if (residuals == ResidualAssignment::kOwner) {
      for (const ClusterScope& scope : d.clusters) {
        for (bool owned : scope.point_is_owned) EXPECT_TRUE(owned);
        for (double weight : scope.weights) EXPECT_EQ(weight, 1.0);
      }
      for (int n : d.copies_of_observation) EXPECT_EQ(n, 1);
    }
    const size_t num_observations = central_->observations.size();
    std::vector<double> weight_sum(num_observations, 0.0);
    std::vector<int> copies(num_observations, 0);
    bool some_shared = false;
    for (const ClusterScope& scope : d.clusters) {
      ASSERT_EQ(scope.weights.size(), scope.observations.size());
      for (size_t k = 0; k < scope.observations.size(); ++k) {
        weight_sum[scope.observations[k]] += scope.weights[k];
        ++copies[scope.observations[k]];
      }
      for (bool shared : scope.frame_is_shared) some_shared |= shared;
    }
    EXPECT_TRUE(some_shared);
    for (size_t n = 0; n < num_observations; ++n) {
      ASSERT_GE(copies[n], 1) << "observation " << n;
      EXPECT_EQ(copies[n], d.copies_of_observation[n]);
      EXPECT_NEAR(weight_sum[n], 1.0, kWeightSumTol) << "observation " << n;
    }
    // Every point is owned by exactly the cluster of its host, and that
    // cluster holds it (all its targets are in the host's scope, eq. 4).
    std::vector<int> owners(central_->inv_dist.size(), 0);
    for (const ClusterScope& scope : d.clusters) {
      for (size_t k = 0; k < scope.points.size(); ++k) {
        if (!scope.point_is_owned[k]) continue;
        ++owners[scope.points[k]];
        EXPECT_EQ(d.owner_of_point[scope.points[k]], scope.cluster);
      }
    }
    for (int count : owners) EXPECT_EQ(count, 1);
  }
}

TEST_F(DecomposeTinyScene, WeightedLocalCostsSumToTheCentralCost) {
  const PhotometricOptions options;
  std::vector<const Image*> all_images;
  for (const Image& image : scene_->images) all_images.push_back(&image);
  const double central_cost =
      EvaluatePhotometricCost(central_->camera, all_images, central_->frames,
                              central_->patches, central_->inv_dist,
                              central_->observations, options)
          .cost;
  ASSERT_GT(central_cost, 0.0);
  for (const auto& [strategy, num_clusters, residuals] : Cases({1, 3, 6}, 3)) {
    SCOPED_TRACE(ToString(strategy) + " L = " + std::to_string(num_clusters) +
                 " " + ToString(residuals));
    const ClusteringResult clustering = Cluster(strategy, num_clusters);
    const Decomposition d = Decompose(*central_, clustering.cluster_of_frame,
                                      num_clusters, 0.0, residuals);
    double sum = 0.0;
    for (int l = 0; l < num_clusters; ++l) {
      const ClusterProblem cluster = MakeClusterProblem(*central_, d, l);
      const std::vector<const Image*> local_images =
          ClusterImages(cluster.scope, scene_->images);
      for (size_t k = 0; k < local_images.size(); ++k) {
        EXPECT_EQ(local_images[k] != nullptr,
                  cluster.scope.frame_needs_image[k]);
      }
      const PhotometricProblemData& data = cluster.data;
      sum += EvaluatePhotometricCost(data.camera, local_images, data.frames,
                                     data.patches, data.inv_dist,
                                     data.observations, options)
                 .cost;
      // A worker builds its problem from exactly this data and these images.
      PhotometricProblem problem(data, local_images, options, 1e-6);
      EXPECT_EQ(problem.num_residual_blocks(),
                static_cast<int64_t>(data.observations.size() +
                                     data.penalties.size()));
    }
    EXPECT_NEAR(sum, central_cost, kCostSumRelTol * central_cost);
  }
}

// TakeClusterProblemWithoutObservations and ClusterObservations in pieces
// make what MakeClusterProblem makes; the cluster's scope in the
// decomposition is left empty.
TEST_F(DecomposeTinyScene, TakingAClusterProblemMovesItsScopeOut) {
  constexpr int kNumClusters = 3;
  const Decomposition whole = Decompose(
      *central_,
      Cluster(ClusteringStrategy::kKMeans, kNumClusters).cluster_of_frame,
      kNumClusters);
  Decomposition d = whole;
  for (int l = 0; l < kNumClusters; ++l) {
    const ClusterProblem expected = MakeClusterProblem(*central_, whole, l);
    ClusterProblem taken =
        TakeClusterProblemWithoutObservations(*central_, &d, l);
    EXPECT_TRUE(taken.data.observations.empty());
    const size_t num_observations = taken.scope.observations.size();
    for (size_t first = 0; first < num_observations; first += 7) {
      const std::vector<PhotometricObservation> piece = ClusterObservations(
          *central_, taken.scope, first, std::min(num_observations, first + 7));
      taken.data.observations.insert(taken.data.observations.end(),
                                     piece.begin(), piece.end());
    }
    EXPECT_EQ(taken.scope.frames, expected.scope.frames);
    EXPECT_EQ(taken.scope.points, expected.scope.points);
    EXPECT_EQ(taken.scope.observations, expected.scope.observations);
    EXPECT_EQ(taken.scope.weights, expected.scope.weights);
    EXPECT_EQ(taken.data.frames, expected.data.frames);
    EXPECT_EQ(taken.data.inv_dist, expected.data.inv_dist);
    ASSERT_EQ(taken.data.observations.size(),
              expected.data.observations.size());
    for (size_t n = 0; n < taken.data.observations.size(); ++n) {
      EXPECT_EQ(taken.data.observations[n].point,
                expected.data.observations[n].point);
      EXPECT_EQ(taken.data.observations[n].target,
                expected.data.observations[n].target);
      EXPECT_EQ(taken.data.observations[n].weight,
                expected.data.observations[n].weight);
    }
    EXPECT_TRUE(d.clusters[l].frames.empty());
    EXPECT_TRUE(d.clusters[l].observations.empty());
  }
  EXPECT_THROW(
      TakeClusterProblemWithoutObservations(*central_, &d, kNumClusters),
      std::invalid_argument);
  const ClusterProblem cluster = MakeClusterProblem(*central_, whole, 0);
  const size_t n = cluster.scope.observations.size();
  EXPECT_TRUE(ClusterObservations(*central_, cluster.scope, n, n).empty());
  EXPECT_THROW(ClusterObservations(*central_, cluster.scope, 0, n + 1),
               std::invalid_argument);
  EXPECT_THROW(ClusterObservations(*central_, cluster.scope, 2, 1),
               std::invalid_argument);
}

TEST_F(DecomposeTinyScene, OneClusterIsTheWholeProblem) {
  const int64_t num_frames = static_cast<int64_t>(central_->frames.size());
  const Decomposition d =
      Decompose(*central_, std::vector<int>(num_frames, 0), 1);
  const ClusterProblem cluster = MakeClusterProblem(*central_, d, 0);
  const PhotometricProblemData& data = cluster.data;
  ASSERT_EQ(cluster.scope.frames.size(), static_cast<size_t>(num_frames));
  for (int64_t i = 0; i < num_frames; ++i) {
    EXPECT_EQ(cluster.scope.frames[i], i);
    EXPECT_FALSE(cluster.scope.frame_is_shared[i]);
    EXPECT_TRUE(cluster.scope.frame_in_partition[i]);
  }
  EXPECT_EQ(data.frames, central_->frames);
  EXPECT_EQ(data.point_hosts, central_->point_hosts);
  EXPECT_EQ(data.inv_dist, central_->inv_dist);
  ASSERT_EQ(data.patches.size(), central_->patches.size());
  for (size_t q = 0; q < data.patches.size(); ++q) {
    EXPECT_EQ(
        std::memcmp(&data.patches[q], &central_->patches[q], sizeof(HostPatch)),
        0);
  }
  ASSERT_EQ(data.observations.size(), central_->observations.size());
  for (size_t n = 0; n < data.observations.size(); ++n) {
    EXPECT_EQ(data.observations[n].host, central_->observations[n].host);
    EXPECT_EQ(data.observations[n].point, central_->observations[n].point);
    EXPECT_EQ(data.observations[n].target, central_->observations[n].target);
    EXPECT_EQ(data.observations[n].weight, 1.0);
  }
  EXPECT_TRUE(data.penalties.empty());
  EXPECT_TRUE(data.constant_frames.empty());
  EXPECT_DOUBLE_EQ(cluster.scope.kappa,
                   2.0 * static_cast<double>(central_->observations.size()) /
                       static_cast<double>(num_frames));
}

TEST_F(DecomposeTinyScene, PenaltiesExactlyOnSharedFrames) {
  const int num_clusters = 4;
  const ClusteringResult clustering =
      Cluster(ClusteringStrategy::kKMeans, num_clusters);
  const Decomposition d =
      Decompose(*central_, clustering.cluster_of_frame, num_clusters);
  for (int l = 0; l < num_clusters; ++l) {
    const ClusterProblem cluster = MakeClusterProblem(*central_, d, l);
    std::vector<bool> has_penalty(cluster.scope.frames.size(), false);
    for (const FramePenalty& penalty : cluster.data.penalties) {
      has_penalty[penalty.frame] = true;
      EXPECT_EQ(penalty.global,
                central_->frames[cluster.scope.frames[penalty.frame]]);
      EXPECT_EQ(penalty.rho.rotation, 0.0);
    }
    EXPECT_EQ(has_penalty, cluster.scope.frame_is_shared);
    // Local observations reference local frames and points consistently.
    for (const PhotometricObservation& obs : cluster.data.observations) {
      EXPECT_EQ(cluster.data.point_hosts[obs.point], obs.host);
      EXPECT_TRUE(cluster.scope.frame_needs_image[obs.target]);
      EXPECT_TRUE(cluster.scope.frame_needs_image[obs.host]);
    }
  }
}

// What a worker does: the cluster problem of the map's data without patches,
// patches made from the cluster's own images, equal to the central ones.
TEST_F(DecomposeTinyScene, PatchesMadeFromTheClusterImagesEqualTheCentralOnes) {
  const PhotometricProblemData without_patches =
      MakeMapProblemData(scene_->synthetic.map);
  EXPECT_TRUE(without_patches.patches.empty());
  const int num_clusters = 3;
  const ClusteringResult clustering =
      Cluster(ClusteringStrategy::kKMeans, num_clusters);
  const Decomposition d =
      Decompose(without_patches, clustering.cluster_of_frame, num_clusters);
  for (int l = 0; l < num_clusters; ++l) {
    ClusterProblem cluster = MakeClusterProblem(without_patches, d, l);
    const ClusterProblem expected = MakeClusterProblem(*central_, d, l);
    MakeHostPatches(ClusterImages(cluster.scope, scene_->images),
                    &cluster.data);
    ASSERT_EQ(cluster.data.patches.size(), expected.data.patches.size());
    for (size_t q = 0; q < cluster.data.patches.size(); ++q) {
      const HostPatch& made = cluster.data.patches[q];
      const HostPatch& central = expected.data.patches[q];
      EXPECT_EQ(made.valid_mask, central.valid_mask);
      for (int k = 0; k < kPatternSize; ++k) {
        EXPECT_EQ(made.intensity_host[k], central.intensity_host[k]);
        for (int c = 0; c < 3; ++c) {
          EXPECT_EQ(made.bearing_host[k][c], central.bearing_host[k][c]);
        }
      }
    }
  }
  // A host without its image is an error naming the frame.
  ClusterProblem cluster = MakeClusterProblem(without_patches, d, 0);
  std::vector<const Image*> images(cluster.scope.frames.size(), nullptr);
  EXPECT_THROW(MakeHostPatches(images, &cluster.data), std::invalid_argument);
}

}  // namespace
}  // namespace dpba
