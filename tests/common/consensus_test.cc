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

namespace dpba {
namespace {

// Poses, brightness and points through one gauge transform (a few
// products of O(1) values).
constexpr double kTransformTol = 1e-12;
// Photometric cost of the same residuals at transformed variables: the
// projections move by rounding only.
constexpr double kCostRelTol = 1e-9;

Vec3 RandomVector(double sigma, std::mt19937* rng) {
  std::normal_distribution<double> normal(0.0, sigma);
  return Vec3(normal(*rng), normal(*rng), normal(*rng));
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

Gauge RandomGauge(std::mt19937* rng) {
  std::uniform_real_distribution<double> log_scale(-0.7, 0.7);
  std::normal_distribution<double> normal(0.0, 1.0);
  Gauge gauge;
  gauge.R_tilde = ExpSO3(RandomVector(0.5, rng)).toRotationMatrix();
  gauge.t_tilde = RandomVector(1.0, rng);
  gauge.s_tilde = std::exp(log_scale(*rng));
  gauge.a_tilde = 0.2 * normal(*rng);
  return gauge;
}

TEST(ConsensusOptions, DefaultsAreTable4) {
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

}  // namespace
}  // namespace dpba
