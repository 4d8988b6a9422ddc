#include "common/geometry/geometry.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace dpba {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRoundTripTol = 1e-12;  // rad
constexpr double kRotationTol = 1e-12;   // Frobenius, on rotation matrices

// Rotation angle between two rotations.
double AngleBetween(const Quat& a, const Quat& b) {
  return a.angularDistance(b);
}

TEST(SO3, ExpLogRoundTrip) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  // Angles from tiny to just below pi, in random directions.
  for (double angle : {0.0, 1e-12, 1e-9, 1e-6, 1e-4, 0.3, 1.0, 2.5, kPi - 1e-3,
                       kPi - 1e-6, kPi - 1e-9}) {
    for (int trial = 0; trial < 5; ++trial) {
      const Vec3 axis =
          Vec3(normal(rng), normal(rng), normal(rng)).normalized();
      const Vec3 omega = angle * axis;
      const Quat q = ExpSO3(omega);
      EXPECT_NEAR(q.norm(), 1.0, 1e-15);
      EXPECT_NEAR(AngleBetween(q, Quat(Eigen::AngleAxisd(angle, axis))), 0.0,
                  kRoundTripTol)
          << "angle " << angle;
      EXPECT_LT((LogSO3(q) - omega).norm(), kRoundTripTol * (1.0 + angle))
          << "angle " << angle;
    }
  }
}

TEST(SO3, LogAtPiHasAnglePi) {
  const Vec3 axis = Vec3(1.0, -2.0, 0.5).normalized();
  const Quat q(Eigen::AngleAxisd(kPi, axis));
  const Vec3 omega = LogSO3(q);
  EXPECT_NEAR(omega.norm(), kPi, kRoundTripTol);
  // At pi the axis is defined up to sign.
  EXPECT_NEAR(std::abs(omega.normalized().dot(axis)), 1.0, kRoundTripTol);
  EXPECT_NEAR(AngleBetween(ExpSO3(omega), q), 0.0, kRoundTripTol);
}

TEST(SO3, LogIgnoresQuaternionSign) {
  const Vec3 omega(0.4, -0.2, 1.1);
  const Quat q = ExpSO3(omega);
  const Quat minus_q(-q.coeffs());
  EXPECT_LT((LogSO3(minus_q) - omega).norm(), kRoundTripTol);
}

TEST(SO3, HatIsCrossProduct) {
  const Vec3 v(0.3, -1.2, 2.0);
  const Vec3 w(-0.7, 0.1, 0.9);
  EXPECT_LT((Hat(v) * w - v.cross(w)).norm(), 1e-15);
  EXPECT_LT((Hat(v) + Hat(v).transpose()).norm(), 1e-15);
}

TEST(SO3, ProjectNoisyRotationIsNearestRotation) {
  std::mt19937 rng(11);
  std::normal_distribution<double> normal(0.0, 1e-3);
  const Mat3 R = ExpSO3(Vec3(0.5, -0.3, 0.8)).toRotationMatrix();
  Mat3 noise;
  for (int i = 0; i < 9; ++i) noise(i / 3, i % 3) = normal(rng);
  const Mat3 projected = ProjectToSO3(R + noise);

  EXPECT_LT((projected.transpose() * projected - Mat3::Identity()).norm(),
            kRotationTol);
  EXPECT_NEAR(projected.determinant(), 1.0, kRotationTol);
  // The projection is closer to the noisy matrix than the true rotation,
  // and stays within the noise level of it.
  EXPECT_LE((projected - (R + noise)).norm(), noise.norm() + kRotationTol);
  EXPECT_LT((projected - R).norm(), noise.norm());
  // Rotations are fixed points.
  EXPECT_LT((ProjectToSO3(R) - R).norm(), kRotationTol);
}

TEST(SO3, ProjectReflectionGivesProperRotation) {
  const Mat3 R = ExpSO3(Vec3(-0.2, 0.9, 0.1)).toRotationMatrix();
  // A reflection through a plane, then a small anisotropic stretch.
  const Mat3 reflection =
      R * Vec3(1.0, 1.0, -1.0).asDiagonal() * Vec3(1.3, 1.1, 0.9).asDiagonal();
  ASSERT_LT(reflection.determinant(), 0.0);
  const Mat3 projected = ProjectToSO3(reflection);
  EXPECT_LT((projected.transpose() * projected - Mat3::Identity()).norm(),
            kRotationTol);
  EXPECT_NEAR(projected.determinant(), 1.0, kRotationTol);
  // The smallest singular direction (the third axis) is the one flipped back.
  EXPECT_LT((projected - R).norm(), kRotationTol);
}

struct NoisyCorrespondences {
  std::vector<Vec3> src;
  std::vector<Vec3> dst;
};

// dst = dst_from_src * src + noise, with `num` random points in a 4 m box.
NoisyCorrespondences MakeCorrespondences(const Sim3& dst_from_src, int num,
                                         double noise_sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(-2.0, 2.0);
  std::normal_distribution<double> noise(0.0, noise_sigma);
  NoisyCorrespondences c;
  for (int i = 0; i < num; ++i) {
    const Vec3 x(uniform(rng), uniform(rng), uniform(rng));
    c.src.push_back(x);
    c.dst.push_back(dst_from_src * x +
                    Vec3(noise(rng), noise(rng), noise(rng)));
  }
  return c;
}

TEST(Umeyama, RecoversSim3FromNoisyPoints) {
  const Sim3 dst_from_src(ExpSO3(Vec3(0.3, -1.1, 2.2)), Vec3(1.0, -4.0, 0.5),
                          2.7);
  const double noise_sigma = 1e-3;  // m
  const NoisyCorrespondences c =
      MakeCorrespondences(dst_from_src, 500, noise_sigma, 3);
  const Sim3 estimate = UmeyamaAlignment(c.src, c.dst, /*with_scale=*/true);

  // With 500 points the estimate's error is far below the point noise.
  const double tol = 10.0 * noise_sigma / std::sqrt(500.0);
  EXPECT_NEAR(estimate.scale / dst_from_src.scale, 1.0, tol);
  EXPECT_LT(AngleBetween(estimate.rotation, dst_from_src.rotation), tol);
  EXPECT_LT((estimate.translation - dst_from_src.translation).norm(),
            10.0 * tol);
  // The fit residual is the noise level.
  double sum_sq = 0.0;
  for (size_t i = 0; i < c.src.size(); ++i) {
    sum_sq += (c.dst[i] - estimate * c.src[i]).squaredNorm();
  }
  const double rms = std::sqrt(sum_sq / c.src.size());
  EXPECT_NEAR(rms / (std::sqrt(3.0) * noise_sigma), 1.0, 0.1);
}

TEST(Umeyama, RecoversSE3WithoutScale) {
  const Sim3 dst_from_src(ExpSO3(Vec3(-2.0, 0.4, 0.7)), Vec3(-3.0, 2.0, 1.0),
                          1.0);
  const double noise_sigma = 1e-3;  // m
  const NoisyCorrespondences c =
      MakeCorrespondences(dst_from_src, 500, noise_sigma, 5);
  const Sim3 estimate = UmeyamaAlignment(c.src, c.dst, /*with_scale=*/false);

  const double tol = 10.0 * noise_sigma / std::sqrt(500.0);
  EXPECT_EQ(estimate.scale, 1.0);
  EXPECT_LT(AngleBetween(estimate.rotation, dst_from_src.rotation), tol);
  EXPECT_LT((estimate.translation - dst_from_src.translation).norm(),
            10.0 * tol);
}

TEST(Umeyama, SE3IgnoresScaleOfData) {
  // Scaled data: SE(3) alignment must keep s = 1 yet find the rotation.
  const Sim3 dst_from_src(ExpSO3(Vec3(0.1, 0.2, -0.3)), Vec3(0.5, 0.0, 0.0),
                          3.0);
  const NoisyCorrespondences c = MakeCorrespondences(dst_from_src, 50, 0.0, 9);
  const Sim3 se3 = UmeyamaAlignment(c.src, c.dst, /*with_scale=*/false);
  const Sim3 sim3 = UmeyamaAlignment(c.src, c.dst, /*with_scale=*/true);
  EXPECT_EQ(se3.scale, 1.0);
  EXPECT_NEAR(sim3.scale, 3.0, 1e-12);
  EXPECT_LT(AngleBetween(se3.rotation, dst_from_src.rotation), 1e-12);
}

TEST(Umeyama, ExactFromThreePoints) {
  const Sim3 dst_from_src(ExpSO3(Vec3(1.0, 0.0, 0.5)), Vec3(0.0, 1.0, 2.0),
                          0.5);
  const std::vector<Vec3> src = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 2, 0)};
  std::vector<Vec3> dst;
  for (const Vec3& x : src) dst.push_back(dst_from_src * x);
  const Sim3 estimate = UmeyamaAlignment(src, dst, /*with_scale=*/true);
  for (size_t i = 0; i < src.size(); ++i) {
    EXPECT_LT((estimate * src[i] - dst[i]).norm(), 1e-12);
  }
}

TEST(Umeyama, RejectsBadInput) {
  const std::vector<Vec3> three(3, Vec3::Zero());
  const std::vector<Vec3> two = {Vec3(0, 0, 0), Vec3(1, 0, 0)};
  const std::vector<Vec3> four = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0),
                                  Vec3(0, 0, 1)};
  EXPECT_THROW(UmeyamaAlignment(two, two, true), std::invalid_argument);
  EXPECT_THROW(UmeyamaAlignment(four, {four[0], four[1], four[2]}, true),
               std::invalid_argument);
  EXPECT_THROW(UmeyamaAlignment(three, four, false), std::invalid_argument);
  // Coincident source points leave the scale undetermined.
  EXPECT_THROW(UmeyamaAlignment(three, three, true), std::invalid_argument);
}

}  // namespace
}  // namespace dpba
