// EvaluatePhotometricCost (eq. 1 without Ceres), the photometric options
// and the Huber and robust norms.
#include "common/photometric/photometric_residual.h"

#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <ceres/ceres.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "common/util/error.h"
#include "common/util/options.h"
#include "tests/support/cameras.h"
#include "tests/support/check_message.h"
#include "tests/support/photometric_test_scene.h"

namespace dpba {
namespace {

using photometric_test::GetScene;
using photometric_test::kNumFrames;
using photometric_test::kOutlierThreshold;
using photometric_test::kPointsPerFrame;
using photometric_test::MakeTargets;
using photometric_test::PerturbState;
using photometric_test::ReferenceProjection;
using photometric_test::Scene;
using test_support::CheckRejects;
using test_support::kCameraModels;

// The same cost summed in different orders (Ceres, threads, reference).
constexpr double kCostRelTol = 1e-10;

TEST(EvaluatePhotometricCost, CountsInvalidPixels) {
  const PhotometricOptions options;
  const Scene& scene = GetScene(CameraModel::kPinhole);
  std::vector<FrameParameters> frames = scene.frames;
  // Frame 1 looks the other way: its targets' pixels are behind it.
  const SE3 turned = SE3(ExpSO3(Vec3(0.0, 3.14159, 0.0)), Vec3::Zero()) *
                     CamFromWorld(frames[1]);
  frames[1] = ToFrameParameters(turned, frames[1][7], frames[1][8]);
  // Point 0 sits on the host image border: 3 of its pixels are invalid.
  std::vector<HostPatch> patches = scene.patches;
  patches[0] = MakeHostPatch(scene.camera, scene.images[0], Vec2(1.0, 100.0));
  const PhotometricCostSummary summary =
      EvaluatePhotometricCost(scene.camera, scene.image_ptrs, frames, patches,
                              scene.inv_dist, scene.observations, options, 2);
  int64_t expected_valid = 0;
  int64_t expected_out = 0;
  int64_t expected_behind = 0;
  for (const PhotometricObservation& obs : scene.observations) {
    const HostPatch& patch = patches[obs.point];
    for (int k = 0; k < kPatternSize; ++k) {
      Vec2 uv;
      if (!(patch.valid_mask & (1u << k))) {
        ++expected_out;
      } else if (!ReferenceProjection(
                     scene, frames[obs.host], frames[obs.target],
                     scene.inv_dist[obs.point], patch, k, &uv)) {
        ++expected_behind;
      } else if (!scene.camera.IsInImage(uv, options.target_margin_px)) {
        ++expected_out;
      } else {
        ++expected_valid;
      }
    }
  }
  EXPECT_GE(expected_behind, kPatternSize * kPointsPerFrame);
  EXPECT_GE(expected_out, 3 * (kNumFrames - 1));
  EXPECT_EQ(summary.num_valid, expected_valid);
  EXPECT_EQ(summary.num_out_of_image, expected_out);
  EXPECT_EQ(summary.num_behind_camera, expected_behind);
}

// Reference eq. (1): each pattern pixel's Huber norm (capped beyond the
// outlier threshold) from plain SE(3) algebra and the image (the patch's
// stored bearings and intensities).
double ReferenceCost(const Scene& scene,
                     const std::vector<FrameParameters>& frames,
                     const std::vector<double>& inv_dist,
                     const std::vector<PhotometricObservation>& observations,
                     const PhotometricOptions& options) {
  double cost = 0.0;
  for (const PhotometricObservation& obs : observations) {
    const HostPatch& patch = scene.patches[obs.point];
    const FrameParameters& host = frames[obs.host];
    const FrameParameters& target = frames[obs.target];
    for (int k = 0; k < kPatternSize; ++k) {
      Vec2 uv;
      if (!ReferenceProjection(scene, host, target, inv_dist[obs.point], patch,
                               k, &uv) ||
          !scene.camera.IsInImage(uv, options.target_margin_px)) {
        continue;
      }
      const Image& image = scene.images[obs.target];
      const double r =
          (image.InterpolateIntensity(uv.x(), uv.y(), options.interpolation) -
           target[8]) -
          std::exp(target[7] - host[7]) * (patch.intensity_host[k] - host[8]);
      cost += obs.weight *
              RobustNorm(r, options.huber_gamma, options.outlier_threshold);
    }
  }
  return cost;
}

TEST(EvaluatePhotometricCost, MatchesCeresAndReference) {
  for (const auto& [jacobians, outlier_threshold] :
       {std::pair{PhotometricJacobians::kAnalytic, 0.0},
        std::pair{PhotometricJacobians::kAutodiff, 0.0},
        std::pair{PhotometricJacobians::kAnalytic, kOutlierThreshold},
        std::pair{PhotometricJacobians::kAutodiff, kOutlierThreshold}}) {
    SCOPED_TRACE(ToString(jacobians) + ", outlier threshold " +
                 std::to_string(outlier_threshold));
    PhotometricOptions options;
    options.jacobians = jacobians;
    options.outlier_threshold = outlier_threshold;
    for (CameraModel model : kCameraModels) {
      SCOPED_TRACE(ToString(model));
      const Scene& scene = GetScene(model);
      std::vector<FrameParameters> frames = scene.frames;
      std::vector<double> inv_dist = scene.inv_dist;
      PerturbState(29, &frames, &inv_dist);
      std::vector<PhotometricObservation> observations = scene.observations;
      std::mt19937 rng(31);
      std::uniform_real_distribution<double> weight(0.2, 1.0);
      for (PhotometricObservation& obs : observations) obs.weight = weight(rng);

      const std::vector<PhotometricTarget> targets =
          MakeTargets(scene, options);
      ceres::Problem problem;
      ceres::Manifold* manifold = CreateFrameManifold(jacobians);
      for (FrameParameters& frame : frames) {
        problem.AddParameterBlock(frame.data(), kFrameAmbientSize, manifold);
      }
      for (const PhotometricObservation& obs : observations) {
        problem.AddResidualBlock(
            CreatePhotometricCostFunction(&scene.patches[obs.point],
                                          &targets[obs.target], obs.weight,
                                          jacobians),
            nullptr, frames[obs.host].data(), frames[obs.target].data(),
            &inv_dist[obs.point]);
      }
      double ceres_cost = 0.0;
      ASSERT_TRUE(problem.Evaluate(ceres::Problem::EvaluateOptions(),
                                   &ceres_cost, nullptr, nullptr, nullptr));

      const PhotometricCostSummary one_thread = EvaluatePhotometricCost(
          scene.camera, scene.image_ptrs, frames, scene.patches, inv_dist,
          observations, options, 1);
      const PhotometricCostSummary three_threads = EvaluatePhotometricCost(
          scene.camera, scene.image_ptrs, frames, scene.patches, inv_dist,
          observations, options, 3);
      const double reference =
          ReferenceCost(scene, frames, inv_dist, observations, options);
      EXPECT_NEAR(one_thread.cost, 2.0 * ceres_cost,
                  kCostRelTol * one_thread.cost);
      EXPECT_NEAR(three_threads.cost, one_thread.cost,
                  kCostRelTol * one_thread.cost);
      EXPECT_NEAR(reference, one_thread.cost, kCostRelTol * one_thread.cost);
      EXPECT_EQ(three_threads.num_valid, one_thread.num_valid);
      if (outlier_threshold > 0.0) {
        // The cap lowers the cost: some residuals lie beyond it.
        PhotometricOptions huber = options;
        huber.outlier_threshold = 0.0;
        EXPECT_LT(one_thread.cost,
                  ReferenceCost(scene, frames, inv_dist, observations, huber));
      }
    }
  }
}

TEST(EvaluatePhotometricCost, WeightsScaleCostLinearly) {
  const PhotometricOptions options;
  const Scene& scene = GetScene(CameraModel::kKannalaBrandt);
  std::vector<FrameParameters> frames = scene.frames;
  std::vector<double> inv_dist = scene.inv_dist;
  PerturbState(37, &frames, &inv_dist);
  auto cost_of = [&](const std::vector<PhotometricObservation>& observations) {
    return EvaluatePhotometricCost(scene.camera, scene.image_ptrs, frames,
                                   scene.patches, inv_dist, observations,
                                   options)
        .cost;
  };
  const double unweighted = cost_of(scene.observations);
  std::vector<PhotometricObservation> observations = scene.observations;
  for (PhotometricObservation& obs : observations) obs.weight = 0.25;
  EXPECT_NEAR(cost_of(observations), 0.25 * unweighted,
              kCostRelTol * unweighted);

  // Per observation: the weighted sum of the single-observation costs.
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> weight(0.1, 1.0);
  double expected = 0.0;
  for (PhotometricObservation& obs : observations) {
    obs.weight = 1.0;
    const double single = cost_of({obs});
    obs.weight = weight(rng);
    expected += obs.weight * single;
  }
  EXPECT_NEAR(cost_of(observations), expected, kCostRelTol * expected);
}

TEST(EvaluatePhotometricCost, RejectsBadIndices) {
  const Scene& scene = GetScene(CameraModel::kPinhole);
  std::vector<PhotometricObservation> observations = {{0, 0, kNumFrames, 1.0}};
  EXPECT_THROW(EvaluatePhotometricCost(
                   scene.camera, scene.image_ptrs, scene.frames, scene.patches,
                   scene.inv_dist, observations, PhotometricOptions()),
               std::invalid_argument);
}

TEST(PhotometricOptions, LoadsFromYamlAndChecks) {
  PhotometricOptions options;
  LoadOptions(YAML::Load("{huber_gamma: 7.5, target_margin_px: 3, "
                         "jacobians: autodiff}"),
              "test.yaml", "photometric.", &options);
  EXPECT_EQ(options.huber_gamma, 7.5);
  EXPECT_EQ(options.target_margin_px, 3.0);
  EXPECT_EQ(options.jacobians, PhotometricJacobians::kAutodiff);
  EXPECT_THROW(LoadOptions(YAML::Load("{jacobians: numeric}"), "test.yaml",
                           "photometric.", &options),
               InputError);

  std::string why;
  options = PhotometricOptions();
  EXPECT_TRUE(options.Check(&why));
  options.target_margin_px = 0.5;
  EXPECT_TRUE(CheckRejects(options, "target_margin_px", 0.5));
  options = PhotometricOptions();
  options.huber_gamma = 0.0;
  EXPECT_TRUE(CheckRejects(options, "huber_gamma", 0.0));
  for (double threshold : {-1.0, 4.0, std::nan("")}) {
    options = PhotometricOptions();
    options.outlier_threshold = threshold;
    EXPECT_TRUE(CheckRejects(options, "outlier_threshold", threshold));
  }
  for (double threshold : {0.0, 5.0, 12.0}) {
    options.outlier_threshold = threshold;
    EXPECT_TRUE(options.Check(&why)) << why;
  }
  for (PhotometricJacobians value :
       {PhotometricJacobians::kAnalytic, PhotometricJacobians::kAutodiff}) {
    PhotometricJacobians parsed;
    ASSERT_TRUE(FromString(ToString(value), &parsed));
    EXPECT_EQ(parsed, value);
  }
}

TEST(HuberNorm, IsQuadraticThenLinear) {
  const double gamma = 5.0;
  EXPECT_DOUBLE_EQ(HuberNorm(3.0, gamma), 9.0);
  EXPECT_DOUBLE_EQ(HuberNorm(-5.0, gamma), 25.0);
  EXPECT_DOUBLE_EQ(HuberNorm(-8.0, gamma), 2.0 * 5.0 * 8.0 - 25.0);
}

TEST(RobustNorm, IsHuberUpToTheOutlierThresholdThenConstant) {
  const double gamma = 5.0;
  for (double r : {-30.0, -8.0, -3.0, 0.0, 4.0, 8.0, 30.0}) {
    EXPECT_EQ(RobustNorm(r, gamma, 0.0), HuberNorm(r, gamma));
  }
  EXPECT_EQ(RobustNorm(-7.0, gamma, 7.0), HuberNorm(7.0, gamma));
  EXPECT_EQ(RobustNorm(6.0, gamma, 7.0), HuberNorm(6.0, gamma));
  EXPECT_EQ(RobustNorm(7.5, gamma, 7.0), HuberNorm(7.0, gamma));
  EXPECT_EQ(RobustNorm(-200.0, gamma, 7.0), HuberNorm(7.0, gamma));
}

}  // namespace
}  // namespace dpba
