#include "common/partition/consensus.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "common/geometry/camera.h"
#include "common/geometry/geometry.h"
#include "common/geometry/image.h"
#include "common/partition/decomposition.h"
#include "common/photometric/frame_manifold.h"
#include "common/photometric/map_problem.h"
#include "common/photometric/photometric_problem.h"
#include "common/photometric/photometric_residual.h"
#include "tests/support/random_gauge.h"

namespace dpba {
namespace {

using test_support::RandomGauge;
using test_support::RandomVector;

// A minimum against a perturbation of it: the same sums in double
// precision, so only their rounding separates equal values.
constexpr double kMinimumRelTol = 1e-12;
// Closed forms against an exact construction (SVD, a few sums).
constexpr double kRecoverTol = 1e-9;
// Poses, brightness and points through one gauge transform (a few
// products of O(1) values).
constexpr double kTransformTol = 1e-12;
// Photometric cost of the same residuals at transformed variables: the
// projections move by rounding only.
constexpr double kCostRelTol = 1e-9;

Mat3 Rotation(const FrameParameters& frame) {
  return CamFromWorld(frame).RotationMatrix();
}
Vec3 Translation(const FrameParameters& frame) {
  return CamFromWorld(frame).translation;
}

FrameParameters RandomFrame(std::mt19937* rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  return ToFrameParameters(
      SE3(ExpSO3(RandomVector(1.5, rng)), RandomVector(2.0, rng)),
      0.3 * normal(*rng), 5.0 * normal(*rng));
}

// `frame` moved on SO(3) (on the left) and in t, a, b by the given sizes.
FrameParameters Perturb(const FrameParameters& frame, double rotation_rad,
                        double translation, double a, double b,
                        std::mt19937* rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  const SE3 pose = CamFromWorld(frame);
  return ToFrameParameters(
      SE3(ExpSO3(RandomVector(rotation_rad, rng)) * pose.rotation,
          pose.translation + RandomVector(translation, rng)),
      frame[7] + a * normal(*rng), frame[8] + b * normal(*rng));
}

TEST(ConsensusOptions, DefaultsAreTable4WithMultipliers) {
  const ConsensusOptions options;
  std::string why;
  EXPECT_TRUE(options.Check(&why)) << why;
  EXPECT_EQ(options.rho0, 1e2);
  EXPECT_EQ(options.alpha_rotation, 1.0);
  EXPECT_EQ(options.alpha_translation, 1.0);
  EXPECT_EQ(options.alpha_a, 1.0);
  EXPECT_EQ(options.alpha_b, 0.02);
  EXPECT_EQ(options.beta, 1.06);
  EXPECT_EQ(options.max_inner_iterations, 5);
  EXPECT_TRUE(options.gauge);
  EXPECT_TRUE(options.multipliers);  // docs/design.md "Multipliers"
}

TEST(ConsensusOptions, CheckRejectsEachBadValueNamingKeyAndValue) {
  struct Case {
    void (*set)(ConsensusOptions*);
    std::string message;
  };
  const Case cases[] = {
      {[](ConsensusOptions* o) { o->rho0 = 0.0; },
       "rho0 must be > 0 and finite, got 0"},
      {[](ConsensusOptions* o) { o->alpha_rotation = -1.0; },
       "alpha_rotation must be > 0 and finite, got -1"},
      {[](ConsensusOptions* o) { o->alpha_translation = 0.0; },
       "alpha_translation must be > 0 and finite, got 0"},
      {[](ConsensusOptions* o) { o->alpha_a = -0.5; },
       "alpha_a must be > 0 and finite, got -0.5"},
      {[](ConsensusOptions* o) { o->alpha_b = 0.0; },
       "alpha_b must be > 0 and finite, got 0"},
      {[](ConsensusOptions* o) { o->beta = 0.9; },
       "beta must be >= 1 and finite, got 0.9"},
      {[](ConsensusOptions* o) { o->max_inner_iterations = 0; },
       "max_inner_iterations must be >= 1, got 0"},
      {[](ConsensusOptions* o) { o->scale_tolerance = -1e-3; },
       "scale_tolerance must be in [0, 1), got -0.001"},
      {[](ConsensusOptions* o) { o->scale_tolerance = 1.0; },
       "scale_tolerance must be in [0, 1), got 1"},
  };
  for (const Case& c : cases) {
    ConsensusOptions options;
    c.set(&options);
    std::string why;
    EXPECT_FALSE(options.Check(&why)) << c.message;
    EXPECT_EQ(why, c.message);
  }
  ConsensusOptions infinite;
  infinite.rho0 = INFINITY;
  std::string why;
  EXPECT_FALSE(infinite.Check(&why));
  EXPECT_EQ(why.rfind("rho0 must be > 0 and finite, got ", 0), 0u) << why;
}

// The paper's Fig. 4 (as in decomposition_test.cc): F^1 = {0, 1},
// F^2 = {2, 3, 4}; C^1 = {0, 1, 2} with 4 residuals, C^2 = {1, 2, 3, 4}
// with 4.
Decomposition Figure4Decomposition() {
  ProblemStructure structure;
  structure.num_frames = 5;
  structure.point_hosts = {0, 1, 2, 3, 1, 0};
  structure.observations = {{0, 0, 1, 1.0}, {1, 1, 2, 1.0}, {1, 4, 0, 1.0},
                            {2, 2, 3, 1.0}, {2, 2, 1, 1.0}, {3, 3, 2, 1.0}};
  return Decompose(structure, {0, 0, 1, 1, 1}, 2);
}

TEST(ConsensusKappa, AveragesOverAllLocalFrameCopies) {
  const Decomposition decomposition = Figure4Decomposition();
  // Σ_l 2 |residuals of l| / Σ_l |C^l| = (8 + 8) / (3 + 4), not the mean of
  // the per-cluster values (8/3 + 2) / 2.
  EXPECT_DOUBLE_EQ(ConsensusKappa(decomposition), 16.0 / 7.0);
  EXPECT_EQ(ConsensusKappa(Decomposition()), 0.0);
}

TEST(ConsensusPenaltyWeights, ScaleWithKappaAlphaAndBeta) {
  const ConsensusOptions options;
  const PenaltyWeights rho = ConsensusPenaltyWeights(options, 2.5, 0);
  EXPECT_DOUBLE_EQ(rho.rotation, 250.0);
  EXPECT_DOUBLE_EQ(rho.translation, 250.0);
  EXPECT_DOUBLE_EQ(rho.a, 250.0);
  EXPECT_DOUBLE_EQ(rho.b, 5.0);
  const PenaltyWeights grown = ConsensusPenaltyWeights(options, 2.5, 250);
  // ρ0 β^250 ≈ 2.1e8 (Table 4).
  EXPECT_NEAR(grown.rotation / 2.5, 2.1e8, 0.05e8);
  EXPECT_DOUBLE_EQ(grown.b / grown.rotation, 0.02);
}

TEST(MakeClusterCopies, KeepsTheSharedFrames) {
  const Decomposition decomposition = Figure4Decomposition();
  std::mt19937 rng(20);
  const ClusterScope& scope = decomposition.clusters[1];  // {1, 2, 3, 4}
  std::vector<FrameParameters> local;
  for (size_t k = 0; k < scope.frames.size(); ++k) {
    local.push_back(RandomFrame(&rng));
  }
  const ClusterCopies copies = MakeClusterCopies(scope, local);
  EXPECT_EQ(copies.frames, (std::vector<int64_t>{1, 2}));
  EXPECT_EQ(copies.local, (std::vector<FrameParameters>{local[0], local[1]}));
  local.pop_back();
  EXPECT_THROW(MakeClusterCopies(scope, local), std::invalid_argument);
}

TEST(ApplyGauge, KeepsRelativePosesAndBrightnessDifferences) {
  std::mt19937 rng(17);
  std::vector<FrameParameters> frames;
  for (int i = 0; i < 6; ++i) frames.push_back(RandomFrame(&rng));
  const Gauge gauge = RandomGauge(&rng);
  std::vector<FrameParameters> transformed = frames;
  std::vector<double> no_points;
  ApplyGauge(gauge, &transformed, &no_points);
  for (size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(transformed[i][8], frames[i][8]);  // b has no gauge
    for (size_t j = 0; j < frames.size(); ++j) {
      const SE3 T_ji =
          CamFromWorld(frames[j]) * CamFromWorld(frames[i]).Inverse();
      const SE3 T_ji_transformed =
          CamFromWorld(transformed[j]) * CamFromWorld(transformed[i]).Inverse();
      EXPECT_LT(
          (T_ji_transformed.RotationMatrix() - T_ji.RotationMatrix()).norm(),
          kTransformTol);
      EXPECT_LT(
          (T_ji_transformed.translation - gauge.s_tilde * T_ji.translation)
              .norm(),
          kTransformTol);
      EXPECT_NEAR(transformed[j][7] - transformed[i][7],
                  frames[j][7] - frames[i][7], kTransformTol);
    }
  }
}

TEST(ApplyGauge, ScalesCameraFrameDistances) {
  // A point X_host = f / d in host i, seen in target j at T_ji X_host: after
  // the transform (d ← d / s̃) both are s̃ times as far.
  std::mt19937 rng(18);
  std::vector<FrameParameters> frames = {RandomFrame(&rng), RandomFrame(&rng)};
  std::vector<double> inv_dist = {0.25, 0.4};
  const Vec3 bearing = RandomVector(1.0, &rng).normalized();
  const Gauge gauge = RandomGauge(&rng);
  std::vector<FrameParameters> transformed_frames = frames;
  std::vector<double> transformed_inv_dist = inv_dist;
  ApplyGauge(gauge, &transformed_frames, &transformed_inv_dist);
  for (size_t q = 0; q < inv_dist.size(); ++q) {
    EXPECT_NEAR(transformed_inv_dist[q], inv_dist[q] / gauge.s_tilde,
                kTransformTol);
    const Vec3 X_host = bearing / inv_dist[q];
    const Vec3 X_host_transformed = bearing / transformed_inv_dist[q];
    EXPECT_LT((X_host_transformed - gauge.s_tilde * X_host).norm(),
              kTransformTol);
    const SE3 target_from_host =
        CamFromWorld(frames[1]) * CamFromWorld(frames[0]).Inverse();
    const SE3 target_from_host_transformed =
        CamFromWorld(transformed_frames[1]) *
        CamFromWorld(transformed_frames[0]).Inverse();
    EXPECT_LT((target_from_host_transformed * X_host_transformed -
               gauge.s_tilde * (target_from_host * X_host))
                  .norm(),
              kTransformTol);
  }

  Gauge flipped = gauge;
  flipped.s_tilde = -1.0;
  EXPECT_THROW(ApplyGauge(flipped, &transformed_frames, &transformed_inv_dist),
               std::invalid_argument);
}

// A smooth texture, different in every frame, so that the residuals are
// far from zero.
cv::Mat TextureImage(int width, int height, double phase) {
  cv::Mat image(height, width, CV_8U);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double value = 128.0 +
                           60.0 * std::sin(0.21 * x + 0.13 * y + phase) +
                           40.0 * std::cos(0.17 * x - 0.23 * y + 2.0 * phase);
      image.at<uint8_t>(y, x) =
          static_cast<uint8_t>(std::clamp(value, 0.0, 255.0));
    }
  }
  return image;
}

TEST(ApplyGauge, LeavesThePhotometricCostUnchanged) {
  // Four frames, each hosting a grid of points seen in all other frames.
  constexpr int kWidth = 160, kHeight = 120, kNumFrames = 4;
  std::mt19937 rng(19);
  std::uniform_real_distribution<double> inv_dist_range(0.2, 0.35);
  PhotometricProblemData data;
  data.camera = Camera(CameraModel::kPinhole, kWidth, kHeight,
                       {120.0, 120.0, 80.0, 60.0}, {});
  std::vector<Image> images;
  for (int i = 0; i < kNumFrames; ++i) {
    images.emplace_back(TextureImage(kWidth, kHeight, 0.7 * i));
    data.frames.push_back(
        Perturb(ToFrameParameters(SE3(), 0.0, 0.0), 0.05, 0.1, 0.1, 3.0, &rng));
  }
  for (int i = 0; i < kNumFrames; ++i) {
    for (double u = 40.0; u <= 120.0; u += 20.0) {
      for (double v = 35.0; v <= 85.0; v += 25.0) {
        const int64_t q = static_cast<int64_t>(data.point_hosts.size());
        data.point_hosts.push_back(i);
        data.patches.push_back(
            MakeHostPatch(data.camera, images[i], Vec2(u, v)));
        data.inv_dist.push_back(inv_dist_range(rng));
        for (int j = 0; j < kNumFrames; ++j) {
          if (j != i) data.observations.push_back({i, q, j, 1.0});
        }
      }
    }
  }
  std::vector<const Image*> image_ptrs;
  for (const Image& image : images) image_ptrs.push_back(&image);
  PhotometricProblem problem(data, image_ptrs, PhotometricOptions(), 1e-6);
  const PhotometricCost before = problem.EvaluateCost();
  ASSERT_GT(before.photometric, 0.0);
  ASSERT_GT(before.num_valid, 0);

  const std::vector<FrameParameters> original_frames = problem.frames();
  std::vector<FrameParameters> frames = original_frames;
  std::vector<double> inv_dist = problem.inv_dist();
  ApplyGauge(RandomGauge(&rng), &frames, &inv_dist);
  problem.SetState(frames, inv_dist);
  ASSERT_NE(problem.frames(), original_frames);
  const PhotometricCost after = problem.EvaluateCost();
  EXPECT_EQ(after.num_valid, before.num_valid);
  EXPECT_EQ(after.num_out_of_image, before.num_out_of_image);
  EXPECT_NEAR(after.photometric, before.photometric,
              kCostRelTol * before.photometric);
}

// The local copy that `gauge` maps onto `global` (eq. 11-12 inverted).
FrameParameters Ungauged(const Gauge& gauge, const FrameParameters& global) {
  const Mat3 R_local = Rotation(global) * gauge.R_tilde.transpose();
  const Vec3 t_local =
      (Translation(global) - R_local * gauge.t_tilde) / gauge.s_tilde;
  return ToFrameParameters(SE3(Quat(R_local), t_local),
                           global[7] - gauge.a_tilde, global[8]);
}

// The weights of the defaults at κ = 3.
PenaltyWeights TestWeights() {
  return ConsensusPenaltyWeights(ConsensusOptions(), 3.0, 0);
}

// Eq. (13) of one cluster: Σ_i P_i^l(Θ_i, θ̃_i^l(θ_i^l, ξ^l)); eq. (10) for
// the identity gauge.
double ClusterConsensusCost(const ClusterCopies& cluster, const Gauge& gauge,
                            const std::vector<FrameParameters>& globals,
                            const PenaltyWeights& rho) {
  double cost = 0.0;
  for (size_t k = 0; k < cluster.frames.size(); ++k) {
    FramePenalty penalty;
    penalty.global = globals[cluster.frames[k]];
    penalty.rho = rho;
    cost += FramePenaltyCost(penalty, ApplyGauge(gauge, cluster.local[k]));
  }
  return cost;
}

double ConsensusCost(const std::vector<ClusterCopies>& clusters,
                     const std::vector<Gauge>& gauges,
                     const std::vector<FrameParameters>& globals,
                     const PenaltyWeights& rho) {
  double cost = 0.0;
  for (size_t l = 0; l < clusters.size(); ++l) {
    cost += ClusterConsensusCost(clusters[l], gauges[l], globals, rho);
  }
  return cost;
}

// Eight frames in three clusters, every frame in two or three of them
// (frame 0 in all); each cluster's copies are a random gauge of the truth
// plus noise of the given size.
struct Scenario {
  std::vector<FrameParameters> truth;
  std::vector<ClusterCopies> clusters;
  std::vector<Gauge> true_gauges;
};

Scenario MakeScenario(unsigned seed, double noise) {
  std::mt19937 rng(seed);
  Scenario scenario;
  for (int i = 0; i < 8; ++i) scenario.truth.push_back(RandomFrame(&rng));
  const std::vector<std::vector<int64_t>> frames = {
      {0, 1, 2, 3, 4, 5}, {0, 1, 2, 6, 7}, {0, 3, 4, 5, 6, 7}};
  for (const std::vector<int64_t>& cluster_frames : frames) {
    const Gauge gauge = RandomGauge(&rng);
    ClusterCopies cluster;
    cluster.frames = cluster_frames;
    for (int64_t i : cluster_frames) {
      cluster.local.push_back(Perturb(Ungauged(gauge, scenario.truth[i]), noise,
                                      noise, noise, noise, &rng));
    }
    scenario.clusters.push_back(cluster);
    scenario.true_gauges.push_back(gauge);
  }
  return scenario;
}

// Checks that `cost` of `minimum` is at most that of every perturbation
// `perturb(minimum, scale, rng)` at several scales.
template <class T, class Cost, class PerturbFn>
void ExpectMinimum(const T& minimum, const Cost& cost,
                   const PerturbFn& perturb) {
  std::mt19937 rng(7);
  const double minimum_cost = cost(minimum);
  for (double scale : {1e-5, 1e-3, 1e-1, 1.0}) {
    for (int trial = 0; trial < 50; ++trial) {
      const double perturbed_cost = cost(perturb(minimum, scale, &rng));
      EXPECT_GE(perturbed_cost, minimum_cost * (1.0 - kMinimumRelTol))
          << "scale " << scale << ", trial " << trial;
    }
  }
}

void ExpectGlobalUpdateIsMinimum(const Scenario& scenario,
                                 const std::vector<Gauge>& gauges) {
  std::vector<FrameParameters> globals(scenario.truth.size());
  UpdateGlobals(scenario.clusters, gauges, &globals);
  const PenaltyWeights rho = TestWeights();
  const auto cost = [&](const std::vector<FrameParameters>& g) {
    return ConsensusCost(scenario.clusters, gauges, g, rho);
  };
  // All frames at once (the cost separates over frames).
  ExpectMinimum(
      globals, cost,
      [](std::vector<FrameParameters> g, double scale, std::mt19937* rng) {
        for (FrameParameters& frame : g) {
          frame = Perturb(frame, scale, scale, scale, scale, rng);
        }
        return g;
      });
}

TEST(UpdateGlobals, MinimisesTheNaiveConsensusCost) {
  // Eq. (10): identity gauges.
  const Scenario scenario = MakeScenario(1, 0.1);
  ExpectGlobalUpdateIsMinimum(scenario,
                              std::vector<Gauge>(scenario.clusters.size()));
}

TEST(UpdateGlobals, MinimisesTheGaugeConsensusCostForFixedGauges) {
  // Eq. (13) over the globals, eq. (22)-(25).
  const Scenario scenario = MakeScenario(2, 0.1);
  std::mt19937 rng(3);
  std::vector<Gauge> gauges;
  for (size_t l = 0; l < scenario.clusters.size(); ++l) {
    gauges.push_back(RandomGauge(&rng));
  }
  ExpectGlobalUpdateIsMinimum(scenario, gauges);
}

TEST(UpdateGlobals, WritesOnlyTheConsensusFrames) {
  const Scenario scenario = MakeScenario(4, 0.1);
  std::vector<FrameParameters> globals(10, FrameParameters{});
  globals[9][8] = 42.0;
  UpdateGlobals(scenario.clusters, std::vector<Gauge>(scenario.clusters.size()),
                &globals);
  EXPECT_EQ(globals[8], FrameParameters{});
  EXPECT_EQ(globals[9][8], 42.0);
  EXPECT_NE(globals[0], FrameParameters{});
}

TEST(UpdateGlobals, RejectsInconsistentInput) {
  const Scenario scenario = MakeScenario(5, 0.1);
  const std::vector<Gauge> gauges(scenario.clusters.size());
  std::vector<FrameParameters> globals(8);
  EXPECT_THROW(UpdateGlobals(scenario.clusters, {}, &globals),
               std::invalid_argument);
  std::vector<FrameParameters> too_few(7);
  EXPECT_THROW(UpdateGlobals(scenario.clusters, gauges, &too_few),
               std::invalid_argument);

  std::vector<ClusterCopies> single_copy = scenario.clusters;
  single_copy[1].frames.pop_back();  // frame 7 only in cluster 2
  single_copy[1].local.pop_back();
  EXPECT_THROW(UpdateGlobals(single_copy, gauges, &globals),
               std::invalid_argument);

  std::vector<ClusterCopies> twice = scenario.clusters;
  twice[0].frames[1] = 0;
  EXPECT_THROW(UpdateGlobals(twice, gauges, &globals), std::invalid_argument);

  std::vector<ClusterCopies> no_copy = scenario.clusters;
  no_copy[0].local.pop_back();
  EXPECT_THROW(UpdateGlobals(no_copy, gauges, &globals), std::invalid_argument);
}

// `gauge` moved in each component by about `scale`.
Gauge PerturbGauge(Gauge gauge, double scale, std::mt19937* rng) {
  std::normal_distribution<double> normal(0.0, scale);
  gauge.R_tilde =
      ExpSO3(RandomVector(scale, rng)).toRotationMatrix() * gauge.R_tilde;
  gauge.t_tilde += RandomVector(scale, rng);
  gauge.s_tilde *= std::exp(normal(*rng));
  gauge.a_tilde += normal(*rng);
  return gauge;
}

TEST(UpdateGauge, MinimisesTheGaugeConsensusCostForFixedGlobals) {
  // Eq. (13) over ξ^l = (R̃, t̃, s̃, ã) for fixed globals (the b term is
  // constant in the gauge).
  const Scenario scenario = MakeScenario(6, 0.1);
  std::mt19937 rng(8);
  std::vector<FrameParameters> globals = scenario.truth;
  for (FrameParameters& frame : globals) {
    frame = Perturb(frame, 0.05, 0.1, 0.05, 1.0, &rng);
  }
  const PenaltyWeights rho = TestWeights();
  for (const ClusterCopies& cluster : scenario.clusters) {
    const GaugeUpdate update = UpdateGauge(cluster, globals, 1e-10);
    ASSERT_FALSE(update.degenerate);
    ASSERT_FALSE(update.scale_fallback);
    ExpectMinimum(
        update.gauge,
        [&](const Gauge& gauge) {
          return ClusterConsensusCost(cluster, gauge, globals, rho);
        },
        PerturbGauge);
  }
}

// Random duals of the given size for every copy of `clusters`.
void AddRandomDuals(double size, std::mt19937* rng,
                    std::vector<ClusterCopies>* clusters) {
  std::normal_distribution<double> normal(0.0, size);
  for (ClusterCopies& cluster : *clusters) {
    cluster.duals.resize(cluster.frames.size());
    for (CopyDual& dual : cluster.duals) {
      dual.R = Mat3::NullaryExpr([&] { return normal(*rng); });
      dual.t = RandomVector(size, rng);
      dual.a = normal(*rng);
      dual.b = normal(*rng);
    }
  }
}

// Σ over the copies of ‖θ̃ + u − Θ‖² with eq. (8)'s residuals at unit
// weights (R as a matrix): what the updates minimise with multipliers.
double AugmentedConsensusCost(const std::vector<ClusterCopies>& clusters,
                              const std::vector<Gauge>& gauges,
                              const std::vector<FrameParameters>& globals) {
  double cost = 0.0;
  for (size_t l = 0; l < clusters.size(); ++l) {
    const ClusterCopies& cluster = clusters[l];
    for (size_t k = 0; k < cluster.frames.size(); ++k) {
      const FrameParameters copy = ApplyGauge(gauges[l], cluster.local[k]);
      const FrameParameters& global = globals[cluster.frames[k]];
      const CopyDual& dual = cluster.duals[k];
      cost += (Rotation(copy) + dual.R - Rotation(global)).squaredNorm() +
              (Translation(copy) + dual.t - Translation(global)).squaredNorm() +
              std::pow(copy[7] + dual.a - global[7], 2) +
              std::pow(copy[8] + dual.b - global[8], 2);
    }
  }
  return cost;
}

TEST(UpdateGlobals, WithDualsMinimisesTheAugmentedConsensusCost) {
  Scenario scenario = MakeScenario(12, 0.1);
  std::mt19937 rng(13);
  AddRandomDuals(0.05, &rng, &scenario.clusters);
  std::vector<Gauge> gauges;
  for (size_t l = 0; l < scenario.clusters.size(); ++l) {
    gauges.push_back(RandomGauge(&rng));
  }
  std::vector<FrameParameters> globals(scenario.truth.size());
  UpdateGlobals(scenario.clusters, gauges, &globals);
  ExpectMinimum(
      globals,
      [&](const std::vector<FrameParameters>& g) {
        return AugmentedConsensusCost(scenario.clusters, gauges, g);
      },
      [](std::vector<FrameParameters> g, double scale, std::mt19937* rng) {
        for (FrameParameters& frame : g) {
          frame = Perturb(frame, scale, scale, scale, scale, rng);
        }
        return g;
      });
}

TEST(UpdateGauge, WithDualsMinimisesTheAugmentedConsensusCost) {
  Scenario scenario = MakeScenario(14, 0.1);
  std::mt19937 rng(15);
  AddRandomDuals(0.05, &rng, &scenario.clusters);
  std::vector<FrameParameters> globals = scenario.truth;
  for (FrameParameters& frame : globals) {
    frame = Perturb(frame, 0.05, 0.1, 0.05, 1.0, &rng);
  }
  for (const ClusterCopies& cluster : scenario.clusters) {
    const GaugeUpdate update = UpdateGauge(cluster, globals, 1e-10);
    ASSERT_FALSE(update.degenerate);
    ExpectMinimum(
        update.gauge,
        [&](const Gauge& gauge) {
          return AugmentedConsensusCost({cluster}, {gauge}, globals);
        },
        PerturbGauge);
  }
}

TEST(UpdateDuals, AddsTheDisagreementToTheScaledDuals) {
  std::mt19937 rng(16);
  const Gauge gauge = RandomGauge(&rng);
  std::vector<FrameParameters> globals = {RandomFrame(&rng), RandomFrame(&rng)};
  ClusterCopies cluster;
  cluster.frames = {1, 0};
  for (int64_t i : cluster.frames) {
    cluster.local.push_back(
        Perturb(Ungauged(gauge, globals[i]), 0.01, 0.02, 0.03, 0.04, &rng));
  }
  UpdateDuals(gauge, globals, 0.5, &cluster);  // from no duals: zero
  ASSERT_EQ(cluster.duals.size(), 2u);
  const std::vector<CopyDual> first = cluster.duals;
  UpdateDuals(gauge, globals, 0.5, &cluster);
  for (size_t k = 0; k < 2; ++k) {
    const FrameParameters copy = ApplyGauge(gauge, cluster.local[k]);
    const FrameParameters& global = globals[cluster.frames[k]];
    const Mat3 dR = Rotation(copy) - Rotation(global);
    const Vec3 dt = Translation(copy) - Translation(global);
    EXPECT_LT((first[k].R - dR).norm(), kTransformTol);
    EXPECT_LT((first[k].t - dt).norm(), kTransformTol);
    EXPECT_NEAR(first[k].a, copy[7] - global[7], kTransformTol);
    EXPECT_NEAR(first[k].b, copy[8] - global[8], kTransformTol);
    EXPECT_LT((cluster.duals[k].R - 1.5 * dR).norm(), kTransformTol);
    EXPECT_LT((cluster.duals[k].t - 1.5 * dt).norm(), kTransformTol);
    EXPECT_NEAR(cluster.duals[k].a, 1.5 * (copy[7] - global[7]), kTransformTol);
    EXPECT_NEAR(cluster.duals[k].b, 1.5 * (copy[8] - global[8]), kTransformTol);
  }
  cluster.duals.pop_back();
  EXPECT_THROW(UpdateDuals(gauge, globals, 1.0, &cluster),
               std::invalid_argument);
}

TEST(ShiftedTarget, SubtractsTheDualAndProjectsTheRotation) {
  std::mt19937 rng(17);
  const FrameParameters global = RandomFrame(&rng);
  const FrameParameters same = ShiftedTarget(global, CopyDual());
  EXPECT_LT((Rotation(same) - Rotation(global)).norm(), kTransformTol);
  EXPECT_LT((Translation(same) - Translation(global)).norm(), kTransformTol);
  CopyDual dual;
  dual.R = 0.01 * Mat3::Ones();
  dual.t = Vec3(0.1, -0.2, 0.3);
  dual.a = 0.5;
  dual.b = -2.0;
  const FrameParameters shifted = ShiftedTarget(global, dual);
  EXPECT_LT(
      (Rotation(shifted) - ProjectToSO3(Rotation(global) - dual.R)).norm(),
      kTransformTol);
  EXPECT_LT((Translation(shifted) - (Translation(global) - dual.t)).norm(),
            kTransformTol);
  EXPECT_NEAR(shifted[7], global[7] - 0.5, kTransformTol);
  EXPECT_NEAR(shifted[8], global[8] + 2.0, kTransformTol);
}

TEST(ComputeConsensusResidual, IsTheRmsDistanceOfTheCopies) {
  std::mt19937 rng(18);
  const Gauge gauge = RandomGauge(&rng);
  const std::vector<FrameParameters> globals = {RandomFrame(&rng),
                                                RandomFrame(&rng)};
  ClusterCopies exact, moved;
  exact.frames = moved.frames = {0, 1};
  for (const FrameParameters& global : globals) {
    exact.local.push_back(Ungauged(gauge, global));
  }
  const ConsensusResidual none =
      ComputeConsensusResidual({exact}, {gauge}, globals);
  EXPECT_LT(none.rotation, kRecoverTol);
  EXPECT_LT(none.translation, kRecoverTol);
  // One of four copies 0.3 m off in t: RMS 0.15 m.
  const SE3 pose = CamFromWorld(globals[1]);
  moved.local = {globals[0],
                 ToFrameParameters(
                     SE3(pose.rotation, pose.translation + Vec3(0.0, 0.3, 0.0)),
                     globals[1][7], globals[1][8])};
  const ConsensusResidual residual = ComputeConsensusResidual(
      {exact, moved}, {gauge, Gauge::Identity()}, globals);
  EXPECT_LT(residual.rotation, kRecoverTol);
  EXPECT_NEAR(residual.translation, 0.15, kRecoverTol);
  EXPECT_THROW(ComputeConsensusResidual({exact}, {}, globals),
               std::invalid_argument);
}

TEST(UpdateGauge, RecoversAnExactGauge) {
  std::mt19937 rng(9);
  std::vector<FrameParameters> globals;
  ClusterCopies cluster;
  const Gauge gauge = RandomGauge(&rng);
  for (int i = 0; i < 5; ++i) {
    globals.push_back(RandomFrame(&rng));
    cluster.frames.push_back(i);
    cluster.local.push_back(Ungauged(gauge, globals.back()));
  }
  const GaugeUpdate update = UpdateGauge(cluster, globals, 1e-10);
  EXPECT_FALSE(update.degenerate);
  EXPECT_FALSE(update.scale_fallback);
  EXPECT_LT((update.gauge.R_tilde - gauge.R_tilde).norm(), kRecoverTol);
  EXPECT_LT((update.gauge.t_tilde - gauge.t_tilde).norm(), kRecoverTol);
  EXPECT_NEAR(update.gauge.s_tilde, gauge.s_tilde, kRecoverTol);
  EXPECT_NEAR(update.solved_s_tilde, gauge.s_tilde, kRecoverTol);
  EXPECT_NEAR(update.gauge.a_tilde, gauge.a_tilde, kRecoverTol);
}

TEST(UpdateGauge, SingleConsensusFrameKeepsUnitScaleAndAlignsTheCopy) {
  std::mt19937 rng(10);
  const std::vector<FrameParameters> globals = {RandomFrame(&rng),
                                                RandomFrame(&rng)};
  ClusterCopies cluster;
  cluster.frames = {1};
  cluster.local = {RandomFrame(&rng)};
  const GaugeUpdate update = UpdateGauge(cluster, globals, 1e-10);
  EXPECT_TRUE(update.degenerate);
  EXPECT_FALSE(update.scale_fallback);
  EXPECT_EQ(update.gauge.s_tilde, 1.0);
  // R̃, t̃ and ã solved for s̃ = 1 put the copy onto its global.
  const FrameParameters aligned = ApplyGauge(update.gauge, cluster.local[0]);
  EXPECT_LT((Rotation(aligned) - Rotation(globals[1])).norm(), kRecoverTol);
  EXPECT_LT((Translation(aligned) - Translation(globals[1])).norm(),
            kRecoverTol);
  EXPECT_NEAR(aligned[7], globals[1][7], kRecoverTol);
}

TEST(UpdateGauge, CoincidentCameraCentresKeepUnitScale) {
  // t_i^l = −R_i^l c: every local camera centre at c, A22 − A12ᵀA12/n = 0.
  std::mt19937 rng(11);
  const Vec3 centre(1.0, -2.0, 0.5);
  std::vector<FrameParameters> globals;
  ClusterCopies cluster;
  for (int i = 0; i < 4; ++i) {
    globals.push_back(RandomFrame(&rng));
    const Quat rotation = ExpSO3(RandomVector(1.0, &rng));
    cluster.frames.push_back(i);
    cluster.local.push_back(
        ToFrameParameters(SE3(rotation, -(rotation * centre)), 0.0, 0.0));
  }
  const GaugeUpdate update = UpdateGauge(cluster, globals, 1e-10);
  EXPECT_TRUE(update.degenerate);
  EXPECT_EQ(update.gauge.s_tilde, 1.0);
}

TEST(UpdateGauge, NoConsensusFrameGivesTheIdentity) {
  const GaugeUpdate update = UpdateGauge(ClusterCopies(), {}, 1e-10);
  EXPECT_TRUE(update.degenerate);
  EXPECT_EQ(update.gauge.R_tilde, Mat3::Identity());
  EXPECT_EQ(update.gauge.t_tilde, Vec3::Zero());
  EXPECT_EQ(update.gauge.s_tilde, 1.0);
  EXPECT_EQ(update.gauge.a_tilde, 0.0);
}

TEST(UpdateGauge, NonPositiveScaleFallsBackToOne) {
  // Copies with the global rotations and mirrored translations t_i^l = −t_i:
  // the regression of eq. (36) gives s̃ = −1.
  std::mt19937 rng(12);
  std::vector<FrameParameters> globals;
  ClusterCopies cluster;
  for (int i = 0; i < 4; ++i) {
    globals.push_back(RandomFrame(&rng));
    FrameParameters mirrored = globals.back();
    for (int k = 4; k < 7; ++k) mirrored[k] = -mirrored[k];
    cluster.frames.push_back(i);
    cluster.local.push_back(mirrored);
  }
  const GaugeUpdate update = UpdateGauge(cluster, globals, 1e-10);
  EXPECT_FALSE(update.degenerate);
  EXPECT_TRUE(update.scale_fallback);
  EXPECT_NEAR(update.solved_s_tilde, -1.0, kRecoverTol);
  EXPECT_EQ(update.gauge.s_tilde, 1.0);
  // t̃ is the least-squares translation for s̃ = 1: with R̃ = I here, the
  // mean of (R_i^l)ᵀ (t_i − t_i^l).
  Vec3 t_expected = Vec3::Zero();
  for (const FrameParameters& frame : globals) {
    t_expected += Rotation(frame).transpose() * 2.0 * Translation(frame) / 4.0;
  }
  EXPECT_LT((update.gauge.t_tilde - t_expected).norm(), kRecoverTol);
  EXPECT_LT((update.gauge.R_tilde - Mat3::Identity()).norm(), kRecoverTol);
}

TEST(RunConsensus, InnerLoopDecreasesTheConsensusCost) {
  // Alternating minimisation of eq. (13): every round lowers it, starting
  // from nogauge's naive update (eq. 10).
  const Scenario scenario = MakeScenario(13, 0.01);
  const PenaltyWeights rho = TestWeights();
  ConsensusOptions options;
  options.gauge = false;
  const ConsensusResult nogauge = RunConsensus(options, scenario.clusters, 8);
  double previous_cost =
      ConsensusCost(scenario.clusters, nogauge.gauges, nogauge.globals, rho);
  const double nogauge_cost = previous_cost;
  options.gauge = true;
  for (int rounds = 1; rounds <= 5; ++rounds) {
    options.max_inner_iterations = rounds;
    const ConsensusResult result = RunConsensus(options, scenario.clusters, 8);
    EXPECT_EQ(result.num_rounds, rounds);
    EXPECT_EQ(result.num_degenerate_clusters, 0);
    EXPECT_EQ(result.num_scale_fallbacks, 0);
    const double cost =
        ConsensusCost(scenario.clusters, result.gauges, result.globals, rho);
    EXPECT_LE(cost, previous_cost * (1.0 + kMinimumRelTol))
        << rounds << " rounds";
    previous_cost = cost;
  }
  // Gauge-related clusters: aligning the gauges removes nearly all of the
  // cost (what is left comes from the noise).
  EXPECT_LT(previous_cost, 1e-3 * nogauge_cost);
}

TEST(RunConsensus, NogaugeGivesIdentityGaugesAndPlainMeans) {
  // Two clusters sharing three frames: the Fréchet mean of two rotations
  // under the Frobenius norm is their geodesic midpoint.
  std::mt19937 rng(14);
  std::vector<ClusterCopies> clusters(2);
  for (ClusterCopies& cluster : clusters) {
    for (int i = 0; i < 3; ++i) {
      cluster.frames.push_back(i + 1);
      cluster.local.push_back(RandomFrame(&rng));
    }
  }
  ConsensusOptions options;
  options.gauge = false;
  const ConsensusResult result = RunConsensus(options, clusters, 5);
  EXPECT_EQ(result.num_rounds, 1);
  ASSERT_EQ(result.gauges.size(), 2u);
  for (const Gauge& gauge : result.gauges) {
    EXPECT_EQ(gauge.R_tilde, Mat3::Identity());
    EXPECT_EQ(gauge.t_tilde, Vec3::Zero());
    EXPECT_EQ(gauge.s_tilde, 1.0);
    EXPECT_EQ(gauge.a_tilde, 0.0);
  }
  ASSERT_EQ(result.globals.size(), 5u);
  for (int k = 0; k < 3; ++k) {
    const FrameParameters& first = clusters[0].local[k];
    const FrameParameters& second = clusters[1].local[k];
    const FrameParameters& global = result.globals[k + 1];
    const Quat q_first = CamFromWorld(first).rotation;
    const Quat midpoint =
        q_first * ExpSO3(0.5 * LogSO3(q_first.conjugate() *
                                      CamFromWorld(second).rotation));
    EXPECT_LT((Rotation(global) - midpoint.toRotationMatrix()).norm(),
              kRecoverTol);
    EXPECT_LT(
        (Translation(global) - 0.5 * (Translation(first) + Translation(second)))
            .norm(),
        kRecoverTol);
    EXPECT_NEAR(global[7], 0.5 * (first[7] + second[7]), kRecoverTol);
    EXPECT_NEAR(global[8], 0.5 * (first[8] + second[8]), kRecoverTol);
  }
  // Frames 0 and 4 are in no cluster: identity, a = b = 0.
  EXPECT_EQ(result.globals[0], ToFrameParameters(SE3(), 0.0, 0.0));
  EXPECT_EQ(result.globals[4], ToFrameParameters(SE3(), 0.0, 0.0));
}

TEST(RunConsensus, CountsScaleFallbacks) {
  // Clusters 0 and 1 hold the truth, cluster 2 its mirror t_i^l = −t_i with
  // zero-mean translations: the first global translations are t_i / 3, so
  // clusters 0 and 1 get s̃ = 1/3 and cluster 2 s̃ = −1/3, replaced by 1.
  std::mt19937 rng(15);
  std::vector<FrameParameters> truth;
  Vec3 mean = Vec3::Zero();
  for (int i = 0; i < 4; ++i) {
    truth.push_back(ToFrameParameters(
        SE3(Quat::Identity(), RandomVector(1.0, &rng)), 0.0, 0.0));
    mean += Translation(truth.back()) / 4.0;
  }
  for (FrameParameters& frame : truth) {
    for (int k = 0; k < 3; ++k) frame[4 + k] -= mean[k];
  }
  std::vector<ClusterCopies> clusters(3);
  for (int l = 0; l < 3; ++l) {
    for (int i = 0; i < 4; ++i) {
      FrameParameters copy = truth[i];
      if (l == 2) {
        for (int k = 4; k < 7; ++k) copy[k] = -copy[k];
      }
      clusters[l].frames.push_back(i);
      clusters[l].local.push_back(copy);
    }
  }
  ConsensusOptions options;
  options.max_inner_iterations = 1;
  const ConsensusResult result = RunConsensus(options, clusters, 4);
  EXPECT_EQ(result.num_scale_fallbacks, 1);
  EXPECT_EQ(result.num_degenerate_clusters, 0);
  EXPECT_NEAR(result.gauges[0].s_tilde, 1.0 / 3.0, kRecoverTol);
  EXPECT_NEAR(result.gauges[1].s_tilde, 1.0 / 3.0, kRecoverTol);
  EXPECT_EQ(result.gauges[2].s_tilde, 1.0);

  options.max_inner_iterations = 5;
  const ConsensusResult five_rounds = RunConsensus(options, clusters, 4);
  EXPECT_GE(five_rounds.num_scale_fallbacks, 5);  // at least one per round
  for (const Gauge& gauge : five_rounds.gauges) EXPECT_GT(gauge.s_tilde, 0.0);
}

TEST(RunConsensus, CountsDegenerateClusters) {
  // Cluster 2 shares only frame 0, cluster 3 nothing.
  std::mt19937 rng(16);
  std::vector<ClusterCopies> clusters(4);
  for (int l = 0; l < 2; ++l) {
    for (int i = 0; i < 4; ++i) {
      clusters[l].frames.push_back(i);
      clusters[l].local.push_back(RandomFrame(&rng));
    }
  }
  clusters[2].frames = {0};
  clusters[2].local = {RandomFrame(&rng)};
  const ConsensusResult result = RunConsensus(ConsensusOptions(), clusters, 4);
  EXPECT_EQ(result.num_degenerate_clusters, 2);
  EXPECT_EQ(result.gauges[2].s_tilde, 1.0);
  EXPECT_EQ(result.gauges[3].R_tilde, Mat3::Identity());
  EXPECT_EQ(result.gauges[3].s_tilde, 1.0);
}

TEST(RunConsensus, RejectsFailedOptions) {
  ConsensusOptions options;
  options.max_inner_iterations = 0;
  EXPECT_THROW(RunConsensus(options, {}, 0), std::invalid_argument);
}

}  // namespace
}  // namespace dpba
