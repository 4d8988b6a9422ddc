#include "common/synth/odometry_drift.h"

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "common/geometry/geometry.h"
#include "tests/support/check_message.h"

namespace dpba {
namespace synth {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
// A straight path along the camera's z axis (forward), 0.1 m per step.
constexpr int kNumPoses = 101;
constexpr double kStep = 0.1;
// Seeds averaged over for the error statistics.
constexpr int kNumSeeds = 200;
// Without noise the walk reproduces the poses to rounding, m or rad.
constexpr double kRoundingTol = 1e-12;
// The mean position error at the path's end exceeds this factor times the
// one at a quarter (a translation-only walk gives 2, the rotation more).
constexpr double kMinGrowthFactor = 1.5;
// Sample standard deviations over kNumSeeds * kNumPoses draws are within
// this relative tolerance of the requested sigma.
constexpr double kSigmaRelTol = 0.05;

std::vector<SE3> StraightPath() {
  std::vector<SE3> world_from_cam;
  for (int k = 0; k < kNumPoses; ++k) {
    world_from_cam.emplace_back(Quat::Identity(), Vec3(0.0, 0.0, kStep * k));
  }
  return world_from_cam;
}

double RotationError(const SE3& a, const SE3& b) {
  return LogSO3(a.rotation.conjugate() * b.rotation).norm();
}

// Mean over the seeds of each pose's centre error.
std::vector<double> MeanPositionErrors(const OdometryDriftOptions& options) {
  const std::vector<SE3> truth = StraightPath();
  std::vector<double> mean(truth.size(), 0.0);
  for (uint64_t seed = 1; seed <= kNumSeeds; ++seed) {
    const OdometryDrift drift = DriftTrajectory(truth, options, seed);
    for (size_t k = 0; k < truth.size(); ++k) {
      mean[k] +=
          (drift.world_from_cam[k].translation - truth[k].translation).norm() /
          kNumSeeds;
    }
  }
  return mean;
}

TEST(OdometryDrift, ZeroSigmasKeepThePoses) {
  const std::vector<SE3> truth = StraightPath();
  const OdometryDrift drift = DriftTrajectory(truth, OdometryDriftOptions(), 1);
  ASSERT_EQ(drift.world_from_cam.size(), truth.size());
  ASSERT_EQ(drift.scale.size(), truth.size());
  for (size_t k = 0; k < truth.size(); ++k) {
    EXPECT_NEAR(
        (drift.world_from_cam[k].translation - truth[k].translation).norm(),
        0.0, kRoundingTol)
        << k;
    EXPECT_NEAR(RotationError(drift.world_from_cam[k], truth[k]), 0.0,
                kRoundingTol)
        << k;
    EXPECT_EQ(drift.scale[k], 1.0);
  }
  EXPECT_TRUE(
      DriftTrajectory({}, OdometryDriftOptions(), 1).world_from_cam.empty());
}

TEST(OdometryDrift, SameSeedSamePosesOtherSeedOthers) {
  OdometryDriftOptions options;
  options.rotation_sigma_deg = 0.1;
  options.translation_sigma = 0.02;
  options.scale_sigma = 0.01;
  options.frame_rotation_sigma_deg = 0.05;
  options.frame_translation_sigma = 0.002;
  const std::vector<SE3> truth = StraightPath();
  const OdometryDrift a = DriftTrajectory(truth, options, 3);
  const OdometryDrift b = DriftTrajectory(truth, options, 3);
  const OdometryDrift c = DriftTrajectory(truth, options, 4);
  for (size_t k = 0; k < truth.size(); ++k) {
    EXPECT_EQ(a.world_from_cam[k].translation, b.world_from_cam[k].translation);
    EXPECT_EQ(a.world_from_cam[k].rotation.coeffs(),
              b.world_from_cam[k].rotation.coeffs());
    EXPECT_EQ(a.scale[k], b.scale[k]);
    EXPECT_NE(a.world_from_cam[k].translation, c.world_from_cam[k].translation)
        << k;
  }
}

TEST(OdometryDrift, FrameNoiseLeavesTheWalkUnchanged) {
  OdometryDriftOptions walk;
  walk.rotation_sigma_deg = 0.1;
  walk.translation_sigma = 0.02;
  walk.scale_sigma = 0.01;
  OdometryDriftOptions noisy = walk;
  noisy.frame_rotation_sigma_deg = 0.5;
  noisy.frame_translation_sigma = 0.01;
  const std::vector<SE3> truth = StraightPath();
  const OdometryDrift a = DriftTrajectory(truth, walk, 5);
  const OdometryDrift b = DriftTrajectory(truth, noisy, 5);
  EXPECT_EQ(a.scale, b.scale);
  for (size_t k = 0; k < truth.size(); ++k) {
    EXPECT_LT(
        (a.world_from_cam[k].translation - b.world_from_cam[k].translation)
            .norm(),
        5.0 * noisy.frame_translation_sigma)
        << k;
    EXPECT_LT(RotationError(a.world_from_cam[k], b.world_from_cam[k]),
              5.0 * kDegToRad * noisy.frame_rotation_sigma_deg)
        << k;
  }
}

TEST(OdometryDrift, WalkAccumulatesAlongThePath) {
  OdometryDriftOptions options;
  options.rotation_sigma_deg = 0.1;
  options.translation_sigma = 0.02;
  const std::vector<double> mean = MeanPositionErrors(options);
  EXPECT_EQ(mean[0], 0.0);  // the first pose is kept
  const size_t quarter = (kNumPoses - 1) / 4;
  EXPECT_GT(mean[quarter], 0.0);
  EXPECT_GT(mean[2 * quarter], mean[quarter]);
  EXPECT_GT(mean[kNumPoses - 1], kMinGrowthFactor * mean[quarter]);
}

TEST(OdometryDrift, FrameNoiseDoesNotAccumulate) {
  OdometryDriftOptions options;
  options.frame_rotation_sigma_deg = 0.2;
  options.frame_translation_sigma = 0.01;
  const std::vector<SE3> truth = StraightPath();
  // Per-axis sums of squares in the first and the second half of the path.
  Vec3 centre_sq[2] = {Vec3::Zero(), Vec3::Zero()};
  Vec3 rotation_sq[2] = {Vec3::Zero(), Vec3::Zero()};
  int count[2] = {0, 0};
  for (uint64_t seed = 1; seed <= kNumSeeds; ++seed) {
    const OdometryDrift drift = DriftTrajectory(truth, options, seed);
    for (size_t k = 0; k < truth.size(); ++k) {
      const int half = 2 * k < truth.size() ? 0 : 1;
      const SE3& pose = drift.world_from_cam[k];
      centre_sq[half] += (pose.translation - truth[k].translation).cwiseAbs2();
      rotation_sq[half] +=
          LogSO3(truth[k].rotation.conjugate() * pose.rotation).cwiseAbs2();
      ++count[half];
    }
  }
  const double rotation_sigma = kDegToRad * options.frame_rotation_sigma_deg;
  for (int half = 0; half < 2; ++half) {
    for (int axis = 0; axis < 3; ++axis) {
      EXPECT_NEAR(std::sqrt(centre_sq[half][axis] / count[half]),
                  options.frame_translation_sigma,
                  kSigmaRelTol * options.frame_translation_sigma)
          << "half " << half << ", axis " << axis;
      EXPECT_NEAR(std::sqrt(rotation_sq[half][axis] / count[half]),
                  rotation_sigma, kSigmaRelTol * rotation_sigma)
          << "half " << half << ", axis " << axis;
    }
  }
}

TEST(OdometryDriftOptions, CheckRejectsNegativeSigmas) {
  std::string why;
  EXPECT_TRUE(OdometryDriftOptions().Check(&why)) << why;
  OdometryDriftOptions options;
  options.rotation_sigma_deg = -0.1;
  EXPECT_TRUE(test_support::CheckRejects(options, "rotation_sigma_deg", -0.1));
  options = OdometryDriftOptions();
  options.translation_sigma = -0.1;
  EXPECT_TRUE(test_support::CheckRejects(options, "translation_sigma", -0.1));
  options = OdometryDriftOptions();
  options.scale_sigma = -0.1;
  EXPECT_TRUE(test_support::CheckRejects(options, "scale_sigma", -0.1));
  options = OdometryDriftOptions();
  options.frame_rotation_sigma_deg = -0.1;
  EXPECT_TRUE(
      test_support::CheckRejects(options, "frame_rotation_sigma_deg", -0.1));
  options = OdometryDriftOptions();
  options.frame_translation_sigma = -0.1;
  EXPECT_TRUE(
      test_support::CheckRejects(options, "frame_translation_sigma", -0.1));
  EXPECT_THROW(DriftTrajectory(StraightPath(), options, 1),
               std::invalid_argument);
}

TEST(PoseDriftOptions, OffByDefaultAndWithoutScaleDrift) {
  PoseDriftOptions options;
  std::string why;
  EXPECT_TRUE(options.Check(&why)) << why;
  EXPECT_FALSE(options.Enabled());
  options.frame_translation_sigma = 0.01;
  EXPECT_TRUE(options.Enabled());
  options.translation_sigma = 0.02;
  options.rotation_sigma_deg = 0.1;
  EXPECT_EQ(options.ToOdometryDrift().scale_sigma, 0.0);
  EXPECT_EQ(options.ToOdometryDrift().translation_sigma, 0.02);
  // DriftPoses is DriftTrajectory with the options' seed.
  options.seed = 7;
  const std::vector<SE3> drifted = DriftPoses(StraightPath(), options);
  const OdometryDrift expected =
      DriftTrajectory(StraightPath(), options.ToOdometryDrift(), 7);
  ASSERT_EQ(drifted.size(), expected.world_from_cam.size());
  for (size_t i = 0; i < drifted.size(); ++i) {
    EXPECT_EQ(drifted[i].translation, expected.world_from_cam[i].translation);
  }
}

TEST(PoseDriftOptions, CheckRejectsNegativeSigmas) {
  PoseDriftOptions options;
  options.rotation_sigma_deg = -0.1;
  EXPECT_TRUE(test_support::CheckRejects(options, "rotation_sigma_deg", -0.1));
  options = PoseDriftOptions();
  options.translation_sigma = -0.1;
  EXPECT_TRUE(test_support::CheckRejects(options, "translation_sigma", -0.1));
  options = PoseDriftOptions();
  options.frame_rotation_sigma_deg = -0.1;
  EXPECT_TRUE(
      test_support::CheckRejects(options, "frame_rotation_sigma_deg", -0.1));
  options = PoseDriftOptions();
  options.frame_translation_sigma = -0.1;
  EXPECT_TRUE(
      test_support::CheckRejects(options, "frame_translation_sigma", -0.1));
  options = PoseDriftOptions();
  options.seed = -1;
  EXPECT_TRUE(test_support::CheckRejects(options, "seed", -1));
  EXPECT_THROW(DriftPoses(StraightPath(), options), std::invalid_argument);
}

}  // namespace
}  // namespace synth
}  // namespace dpba
