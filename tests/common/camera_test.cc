#include "common/geometry/camera.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

#include <ceres/jet.h>
#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "tests/support/cameras.h"

namespace dpba {
namespace {

using test_support::MakeCamera;

// Pixel agreement of two implementations of the same formula.
constexpr double kProjectionTolPx = 1e-9;
// Round trip through Unproject, whose iterations stop at 1e-10 px.
constexpr double kRoundTripTolPx = 1e-9;
// Relative agreement of analytic and central numeric Jacobians.
constexpr double kNumericJacobianRelTol = 1e-6;
// Relative agreement of analytic and autodiff Jacobians.
constexpr double kJetJacobianRelTol = 1e-10;
// Angle between a recovered bearing and the true direction, in radians.
constexpr double kBearingTolRad = 1e-10;

// Points in front of the camera whose pixels fall near the image (a 20%
// border around it), at distances 0.5..20.
std::vector<Eigen::Vector3d> RandomVisiblePoints(const Camera& camera, int n,
                                                 unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u_dist(-0.2 * camera.width(),
                                                1.2 * camera.width());
  std::uniform_real_distribution<double> v_dist(-0.2 * camera.height(),
                                                1.2 * camera.height());
  std::uniform_real_distribution<double> distance(0.5, 20.0);
  std::vector<Eigen::Vector3d> points;
  while (static_cast<int>(points.size()) < n) {
    Eigen::Vector3d bearing;
    const Eigen::Vector2d uv(u_dist(rng), v_dist(rng));
    if (!camera.Unproject(uv, &bearing)) continue;
    points.push_back(distance(rng) * bearing);
  }
  return points;
}

double RelativeError(const Eigen::MatrixXd& actual,
                     const Eigen::MatrixXd& expected) {
  return (actual - expected).norm() / std::max(expected.norm(), 1e-300);
}

// TUM RGB-D fr1: radtan with k3 (OpenCV's 5-coefficient plumb bob).
Camera TumFr1Camera() {
  return Camera(CameraModel::kRadTan, 640, 480, {517.3, 516.5, 318.6, 255.3},
                {0.2624, -0.9531, -0.0054, 0.0026, 1.1633});
}

// One camera per model, and radtan with k3.
std::vector<Camera> TestCameras() {
  std::vector<Camera> cameras;
  for (CameraModel model : test_support::kCameraModels) {
    cameras.push_back(MakeCamera(model));
  }
  cameras.push_back(TumFr1Camera());
  return cameras;
}

class CameraModels : public testing::TestWithParam<Camera> {};

TEST_P(CameraModels, UnprojectThenProjectRoundTripsOverWholeImage) {
  const Camera& camera = GetParam();
  const double step = 4.0;
  int count = 0;
  for (double v = 0.0; v <= camera.height() - 1; v += step) {
    for (double u = 0.0; u <= camera.width() - 1; u += step) {
      for (const Eigen::Vector2d& uv :
           {Eigen::Vector2d(u, v), Eigen::Vector2d(camera.width() - 1.0, v),
            Eigen::Vector2d(u, camera.height() - 1.0)}) {
        Eigen::Vector3d bearing;
        ASSERT_TRUE(camera.Unproject(uv, &bearing)) << uv.transpose();
        EXPECT_NEAR(bearing.norm(), 1.0, 1e-14);
        for (double distance : {0.3, 7.0}) {
          Eigen::Vector2d reprojected;
          ASSERT_TRUE(camera.Project(Eigen::Vector3d(distance * bearing),
                                     &reprojected));
          EXPECT_LT((reprojected - uv).norm(), kRoundTripTolPx)
              << uv.transpose();
        }
        ++count;
      }
    }
  }
  EXPECT_GT(count, 20000);
}

TEST_P(CameraModels, ProjectThenUnprojectRecoversBearing) {
  const Camera& camera = GetParam();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> coord(-1.0, 1.0);
  int projected = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d point(coord(rng), coord(rng), 1.5 + coord(rng));
    Eigen::Vector2d uv;
    if (!camera.Project(point, &uv) || !camera.IsInImage(uv, 0.0)) continue;
    Eigen::Vector3d bearing;
    ASSERT_TRUE(camera.Unproject(uv, &bearing));
    EXPECT_LT(std::atan2(bearing.cross(point).norm(), bearing.dot(point)),
              kBearingTolRad);
    ++projected;
  }
  EXPECT_GT(projected, 500);
}

TEST_P(CameraModels, AnalyticJacobianMatchesCentralDifferences) {
  const Camera& camera = GetParam();
  std::vector<Eigen::Vector3d> points = RandomVisiblePoints(camera, 300, 11);
  // On and very near the optical axis.
  points.emplace_back(0.0, 0.0, 2.0);
  points.emplace_back(1e-7, -2e-7, 1.0);
  for (const Eigen::Vector3d& point : points) {
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> J;
    ASSERT_TRUE(camera.Project(point, &uv, &J));
    Eigen::Matrix<double, 2, 3> J_numeric;
    const double h = 1e-6 * point.norm();
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d plus = point;
      Eigen::Vector3d minus = point;
      plus[k] += h;
      minus[k] -= h;
      Eigen::Vector2d uv_plus, uv_minus;
      ASSERT_TRUE(camera.Project(plus, &uv_plus));
      ASSERT_TRUE(camera.Project(minus, &uv_minus));
      J_numeric.col(k) = (uv_plus - uv_minus) / (2.0 * h);
    }
    EXPECT_LT(RelativeError(J, J_numeric), kNumericJacobianRelTol)
        << "point " << point.transpose() << "\n"
        << J << "\nvs\n"
        << J_numeric;
  }
}

TEST_P(CameraModels, TemplatedProjectMatchesAnalyticVersion) {
  const Camera& camera = GetParam();
  for (const Eigen::Vector3d& point : RandomVisiblePoints(camera, 300, 13)) {
    Eigen::Vector2d uv, uv_with_jacobian;
    Eigen::Matrix<double, 2, 3> J;
    double uv_templated[2];
    ASSERT_TRUE(camera.Project(point.data(), uv_templated));
    ASSERT_TRUE(camera.Project(point, &uv));
    ASSERT_TRUE(camera.Project(point, &uv_with_jacobian, &J));
    EXPECT_EQ(uv.x(), uv_templated[0]);
    EXPECT_EQ(uv.y(), uv_templated[1]);
    EXPECT_LT((uv_with_jacobian - uv).norm(), kProjectionTolPx);
  }
}

TEST_P(CameraModels, JetProjectGivesAnalyticJacobian) {
  using Jet = ceres::Jet<double, 3>;
  const Camera& camera = GetParam();
  std::vector<Eigen::Vector3d> points = RandomVisiblePoints(camera, 300, 17);
  points.emplace_back(0.0, 0.0, 2.0);
  points.emplace_back(1e-7, -2e-7, 1.0);
  for (const Eigen::Vector3d& point : points) {
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> J;
    ASSERT_TRUE(camera.Project(point, &uv, &J));
    Jet point_jet[3];
    for (int k = 0; k < 3; ++k) point_jet[k] = Jet(point[k], k);
    Jet uv_jet[2];
    ASSERT_TRUE(camera.Project(point_jet, uv_jet));
    Eigen::Matrix<double, 2, 3> J_jet;
    J_jet.row(0) = uv_jet[0].v.transpose();
    J_jet.row(1) = uv_jet[1].v.transpose();
    ASSERT_TRUE(J_jet.allFinite()) << point.transpose();
    EXPECT_LT(RelativeError(J_jet, J), kJetJacobianRelTol)
        << "point " << point.transpose();
    EXPECT_LT(std::abs(uv_jet[0].a - uv.x()) + std::abs(uv_jet[1].a - uv.y()),
              kProjectionTolPx);
  }
}

TEST_P(CameraModels, RejectsPointAtCameraCentre) {
  const Camera& camera = GetParam();
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3> J;
  EXPECT_FALSE(camera.Project(Eigen::Vector3d::Zero(), &uv));
  EXPECT_FALSE(camera.Project(Eigen::Vector3d::Zero(), &uv, &J));
}

TEST_P(CameraModels, UnprojectRejectsNonFinitePixel) {
  const Camera& camera = GetParam();
  Eigen::Vector3d bearing;
  EXPECT_FALSE(camera.Unproject(Eigen::Vector2d(NAN, 10.0), &bearing));
  EXPECT_FALSE(camera.Unproject(Eigen::Vector2d(10.0, INFINITY), &bearing));
}

// A point projects at level l where its full-resolution pixel maps to
// (PixelAtLevel): the pyramid's cameras see the same rays.
TEST_P(CameraModels, CameraAtLevelProjectsToThePixelAtLevel) {
  const Camera& camera = GetParam();
  for (int level = 1; level <= 3; ++level) {
    const Camera coarse = camera.AtLevel(level);
    EXPECT_EQ(coarse.width(), camera.width() >> level);
    EXPECT_EQ(coarse.height(), camera.height() >> level);
    for (const Eigen::Vector3d point :
         {Eigen::Vector3d(0.1, -0.2, 1.5), Eigen::Vector3d(-0.4, 0.3, 2.0)}) {
      Eigen::Vector2d uv, uv_coarse;
      ASSERT_TRUE(camera.Project(point, &uv));
      ASSERT_TRUE(coarse.Project(point, &uv_coarse));
      EXPECT_LT((uv_coarse - Camera::PixelAtLevel(uv, level)).norm(), 1e-9)
          << level;
    }
  }
  EXPECT_THROW(camera.AtLevel(-1), std::invalid_argument);
  EXPECT_THROW(camera.AtLevel(20), std::invalid_argument);
}

INSTANTIATE_TEST_SUITE_P(AllModels, CameraModels,
                         testing::ValuesIn(TestCameras()),
                         [](const testing::TestParamInfo<Camera>& info) {
                           return ToString(info.param.model()) +
                                  (info.param.distortion().size() == 5 ? "_k3"
                                                                       : "");
                         });

// OpenCV's camera matrix of a camera.
cv::Matx33d CameraMatrix(const Camera& camera) {
  const auto& k = camera.intrinsics();
  return cv::Matx33d(k[0], 0.0, k[2], 0.0, k[1], k[3], 0.0, 0.0, 1.0);
}

std::vector<cv::Point3d> ToCv(const std::vector<Eigen::Vector3d>& points) {
  std::vector<cv::Point3d> cv_points;
  for (const Eigen::Vector3d& p : points) {
    cv_points.emplace_back(p.x(), p.y(), p.z());
  }
  return cv_points;
}

void ExpectMatchesOpenCv(const Camera& camera,
                         const std::vector<Eigen::Vector3d>& points,
                         const std::vector<cv::Point2d>& cv_uv) {
  ASSERT_EQ(points.size(), cv_uv.size());
  for (size_t i = 0; i < points.size(); ++i) {
    Eigen::Vector2d uv;
    ASSERT_TRUE(camera.Project(points[i], &uv));
    EXPECT_NEAR(uv.x(), cv_uv[i].x, kProjectionTolPx) << points[i].transpose();
    EXPECT_NEAR(uv.y(), cv_uv[i].y, kProjectionTolPx) << points[i].transpose();
  }
}

TEST(Camera, RadTanMatchesOpenCvProjectPoints) {
  const Camera camera = MakeCamera(CameraModel::kRadTan);
  const std::vector<Eigen::Vector3d> points =
      RandomVisiblePoints(camera, 500, 3);
  std::vector<double> dist = camera.distortion();
  dist.push_back(0.0);  // k3
  std::vector<cv::Point2d> cv_uv;
  cv::projectPoints(ToCv(points), cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0),
                    CameraMatrix(camera), dist, cv_uv);
  ExpectMatchesOpenCv(camera, points, cv_uv);
}

TEST(Camera, RadTanWithK3MatchesOpenCvProjectPoints) {
  const Camera camera = TumFr1Camera();
  const std::vector<Eigen::Vector3d> points =
      RandomVisiblePoints(camera, 500, 6);
  std::vector<cv::Point2d> cv_uv;
  cv::projectPoints(ToCv(points), cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0),
                    CameraMatrix(camera), camera.distortion(), cv_uv);
  ExpectMatchesOpenCv(camera, points, cv_uv);
}

TEST(Camera, RadTanWithZeroK3EqualsFourCoefficients) {
  const Camera camera = MakeCamera(CameraModel::kRadTan);
  std::vector<double> distortion = camera.distortion();
  distortion.push_back(0.0);
  const Camera with_k3(CameraModel::kRadTan, camera.width(), camera.height(),
                       camera.intrinsics(), distortion);
  EXPECT_EQ(with_k3.max_radius2(), camera.max_radius2());
  for (const Eigen::Vector3d& point : RandomVisiblePoints(camera, 100, 8)) {
    Eigen::Vector2d uv, uv_with_k3;
    Eigen::Matrix<double, 2, 3> J, J_with_k3;
    ASSERT_TRUE(camera.Project(point, &uv, &J));
    ASSERT_TRUE(with_k3.Project(point, &uv_with_k3, &J_with_k3));
    EXPECT_EQ(uv, uv_with_k3);
    EXPECT_EQ(J, J_with_k3);
  }
}

TEST(Camera, PinholeMatchesOpenCvProjectPoints) {
  const Camera camera = MakeCamera(CameraModel::kPinhole);
  const std::vector<Eigen::Vector3d> points =
      RandomVisiblePoints(camera, 500, 4);
  std::vector<cv::Point2d> cv_uv;
  cv::projectPoints(ToCv(points), cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0),
                    CameraMatrix(camera), cv::noArray(), cv_uv);
  ExpectMatchesOpenCv(camera, points, cv_uv);
}

TEST(Camera, KannalaBrandtMatchesOpenCvFisheyeProjectPoints) {
  const Camera camera = MakeCamera(CameraModel::kKannalaBrandt);
  // OpenCV's fisheye model divides by z, so only points with z > 0.
  std::vector<Eigen::Vector3d> points = RandomVisiblePoints(camera, 500, 5);
  points.erase(
      std::remove_if(points.begin(), points.end(),
                     [](const Eigen::Vector3d& p) { return p.z() <= 0.05; }),
      points.end());
  ASSERT_GT(points.size(), 400u);
  std::vector<cv::Point2d> cv_uv;
  cv::fisheye::projectPoints(ToCv(points), cv_uv, cv::Vec3d(0, 0, 0),
                             cv::Vec3d(0, 0, 0), CameraMatrix(camera),
                             camera.distortion());
  ExpectMatchesOpenCv(camera, points, cv_uv);
}

TEST(Camera, PinholeAndRadTanRejectPointsBehindCamera) {
  for (const Camera& camera :
       {MakeCamera(CameraModel::kPinhole), MakeCamera(CameraModel::kRadTan)}) {
    SCOPED_TRACE(ToString(camera.model()));
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> J;
    double uv_templated[2];
    for (const Eigen::Vector3d& point :
         {Eigen::Vector3d(0.1, 0.2, -1.0), Eigen::Vector3d(0.1, 0.2, 0.0),
          Eigen::Vector3d(0.0, 0.0, 0.5 * Camera::kMinDepth)}) {
      EXPECT_FALSE(camera.Project(point, &uv));
      EXPECT_FALSE(camera.Project(point, &uv, &J));
      EXPECT_FALSE(camera.Project(point.data(), uv_templated));
    }
    EXPECT_TRUE(camera.Project(
        Eigen::Vector3d(0.0, 0.0, 2.0 * Camera::kMinDepth), &uv));
  }
}

TEST(Camera, KannalaBrandtProjectsBeyondNinetyDegrees) {
  const Camera camera = MakeCamera(CameraModel::kKannalaBrandt);
  EXPECT_DOUBLE_EQ(camera.max_theta(), Camera::kMaxFisheyeTheta);
  // 100 degrees off the optical axis, behind the image plane.
  const double theta = 100.0 * M_PI / 180.0;
  const Eigen::Vector3d point(std::sin(theta), 0.0, std::cos(theta));
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3> J;
  ASSERT_TRUE(camera.Project(point, &uv, &J));
  const std::vector<double>& k = camera.distortion();
  const double t2 = theta * theta;
  const double theta_d =
      theta * (1.0 + k[0] * t2 + k[1] * t2 * t2 + k[2] * t2 * t2 * t2 +
               k[3] * t2 * t2 * t2 * t2);
  EXPECT_NEAR(uv.x(), camera.intrinsics()[2] + camera.intrinsics()[0] * theta_d,
              kProjectionTolPx);
  EXPECT_NEAR(uv.y(), camera.intrinsics()[3], kProjectionTolPx);
  Eigen::Vector3d bearing;
  ASSERT_TRUE(camera.Unproject(uv, &bearing));
  EXPECT_LT((bearing - point).norm(), kBearingTolRad);
  // Straight behind the camera is outside the domain.
  EXPECT_FALSE(camera.Project(Eigen::Vector3d(0.0, 0.0, -1.0), &uv));
  EXPECT_FALSE(camera.Project(Eigen::Vector3d(0.1, 0.0, -1.0), &uv, &J));
}

TEST(Camera, KannalaBrandtDomainEndsWhereDistortionFolds) {
  // theta_d = theta (1 - 0.2 theta^2) peaks where 1 - 0.6 theta^2 = 0.
  const Camera camera(CameraModel::kKannalaBrandt, 640, 480,
                      {300.0, 300.0, 320.0, 240.0}, {-0.2, 0.0, 0.0, 0.0});
  const double theta_fold = std::sqrt(1.0 / 0.6);
  EXPECT_NEAR(camera.max_theta(), theta_fold, 1e-12);
  Eigen::Vector2d uv;
  for (const auto& [theta, valid] : {std::pair{theta_fold - 1e-3, true},
                                     std::pair{theta_fold + 1e-3, false}}) {
    const Eigen::Vector3d point(std::sin(theta), 0.0, std::cos(theta));
    EXPECT_EQ(camera.Project(point, &uv), valid) << theta;
    double uv_templated[2];
    EXPECT_EQ(camera.Project(point.data(), uv_templated), valid) << theta;
  }
  // Pixels beyond theta_d(theta_fold) have no inverse.
  const double theta_d_max = theta_fold * (1.0 - 0.2 * theta_fold * theta_fold);
  Eigen::Vector3d bearing;
  EXPECT_TRUE(camera.Unproject(
      Eigen::Vector2d(320.0 + 300.0 * (theta_d_max - 1e-4), 240.0), &bearing));
  EXPECT_FALSE(camera.Unproject(
      Eigen::Vector2d(320.0 + 300.0 * (theta_d_max + 1e-4), 240.0), &bearing));
}

TEST(Camera, KannalaBrandtAxisSeriesMatchesClosedForm) {
  const Camera camera = MakeCamera(CameraModel::kKannalaBrandt);
  const std::vector<double>& k = camera.distortion();
  // Just inside and just outside the series region r^2 < 1e-8 z^2.
  for (double r_over_z : {0.999e-4, 1.001e-4}) {
    const long double z = 0.8L;
    const long double x = 0.6L * r_over_z * z;
    const long double y = -0.8L * r_over_z * z;
    const long double r = std::sqrt(x * x + y * y);
    const long double theta = std::atan2(r, z);
    const long double t2 = theta * theta;
    const long double theta_d =
        theta * (1 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))));
    const double u_expected =
        static_cast<double>(380.0L * theta_d * x / r + 376.0L);
    const double v_expected =
        static_cast<double>(380.0L * theta_d * y / r + 240.0L);
    Eigen::Vector2d uv;
    ASSERT_TRUE(camera.Project(
        Eigen::Vector3d(static_cast<double>(x), static_cast<double>(y),
                        static_cast<double>(z)),
        &uv));
    EXPECT_NEAR(uv.x(), u_expected, 1e-11) << r_over_z;
    EXPECT_NEAR(uv.y(), v_expected, 1e-11) << r_over_z;
  }
}

TEST(Camera, KannalaBrandtUnprojectFailsOutsideDomain) {
  const Camera camera = MakeCamera(CameraModel::kKannalaBrandt);
  Eigen::Vector3d bearing;
  // theta_d = 10 rad is beyond theta_d(max_theta).
  EXPECT_FALSE(
      camera.Unproject(Eigen::Vector2d(376.0 + 3800.0, 240.0), &bearing));
}

TEST(Camera, RadTanDomainEndsWhereDistortionFolds) {
  // r (1 - 0.5 r^2) peaks at r^2 = 1/1.5.
  const Camera camera(CameraModel::kRadTan, 640, 480,
                      {300.0, 300.0, 320.0, 240.0}, {-0.5, 0.0, 0.0, 0.0});
  const double r_fold = std::sqrt(1.0 / 1.5);
  EXPECT_NEAR(camera.max_radius2(), 1.0 / 1.5, 1e-15);
  EXPECT_TRUE(std::isinf(MakeCamera(CameraModel::kRadTan).max_radius2()));
  Eigen::Vector2d uv;
  EXPECT_TRUE(camera.Project(Eigen::Vector3d(r_fold - 1e-3, 0.0, 1.0), &uv));
  EXPECT_FALSE(camera.Project(Eigen::Vector3d(r_fold + 1e-3, 0.0, 1.0), &uv));
  // A far-off point would fold back into the image without the check.
  const Eigen::Vector3d far_off(1.6, 0.0, 1.0);
  EXPECT_FALSE(camera.Project(far_off, &uv));
  // Pixels beyond the fold radius have no inverse.
  const double rd_max = r_fold * (1.0 - 0.5 * r_fold * r_fold);
  Eigen::Vector3d bearing;
  EXPECT_TRUE(camera.Unproject(
      Eigen::Vector2d(320.0 + 300.0 * (rd_max - 1e-3), 240.0), &bearing));
  EXPECT_FALSE(camera.Unproject(
      Eigen::Vector2d(320.0 + 300.0 * (rd_max + 1e-3), 240.0), &bearing));
}

// r_d(r) = r (1 + k1 r^2 + k2 r^4 + k3 r^6), the radial function of radtan.
double RadTanRadial(const std::vector<double>& k, double r) {
  const double s = r * r;
  return r * (1.0 + s * (k[0] + s * (k[1] + s * k[4])));
}

TEST(Camera, RadTanWithK3DomainEndsAtTheFirstFold) {
  // dr_d/dr = 1 + 3 k1 s + 5 k2 s^2 + 7 k3 s^3 (s = r^2): (1 - 2s)(1 - 4s)
  // (1 + s) folds at s = 0.25 and increases again beyond s = 0.5; 1 - s^3
  // folds at s = 1.
  for (const auto& [k, s_fold] :
       {std::pair{std::vector<double>{-5.0 / 3.0, 0.4, 0.0, 0.0, 8.0 / 7.0},
                  0.25},
        std::pair{std::vector<double>{0.0, 0.0, 0.0, 0.0, -1.0 / 7.0}, 1.0}}) {
    SCOPED_TRACE(s_fold);
    const Camera camera(CameraModel::kRadTan, 640, 480,
                        {300.0, 300.0, 320.0, 240.0}, k);
    EXPECT_NEAR(camera.max_radius2(), s_fold, 1e-12);
    const double r_fold = std::sqrt(s_fold);
    EXPECT_LT(RadTanRadial(k, r_fold - 1e-3), RadTanRadial(k, r_fold));
    EXPECT_GT(RadTanRadial(k, r_fold), RadTanRadial(k, r_fold + 1e-3));
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> J;
    double uv_templated[2];
    const Eigen::Vector3d inside(r_fold - 1e-3, 0.0, 1.0);
    EXPECT_TRUE(camera.Project(inside, &uv, &J));
    EXPECT_TRUE(camera.Project(inside.data(), uv_templated));
    // Also beyond the second root, where r_d increases again.
    for (double r : {r_fold + 1e-3, 1.1}) {
      const Eigen::Vector3d outside(r, 0.0, 1.0);
      EXPECT_FALSE(camera.Project(outside, &uv, &J)) << r;
      EXPECT_FALSE(camera.Project(outside.data(), uv_templated)) << r;
    }
  }
}

TEST(Camera, TumFr1ImageLiesInsideTheRadTanDomain) {
  // Its dr_d/dr is at least 1: 1 at s = 0, a local minimum 1.025 at s = 0.27.
  const Camera camera = TumFr1Camera();
  EXPECT_TRUE(std::isinf(camera.max_radius2()));
  const double u_max = camera.width() - 1.0;
  const double v_max = camera.height() - 1.0;
  for (const Eigen::Vector2d& corner :
       {Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(u_max, 0.0),
        Eigen::Vector2d(0.0, v_max), Eigen::Vector2d(u_max, v_max)}) {
    Eigen::Vector3d bearing;
    ASSERT_TRUE(camera.Unproject(corner, &bearing)) << corner.transpose();
    const double r2 = (bearing.x() * bearing.x() + bearing.y() * bearing.y()) /
                      (bearing.z() * bearing.z());
    EXPECT_LT(r2, camera.max_radius2());
  }
}

TEST(Camera, RadTanTakesFourOrFiveCoefficients) {
  for (size_t count : {3u, 6u}) {
    EXPECT_THROW(
        Camera(CameraModel::kRadTan, 640, 480, {517.3, 516.5, 318.6, 255.3},
               std::vector<double>(count, 0.0)),
        std::invalid_argument)
        << count;
  }
  EXPECT_EQ(DistortionCountMismatch(CameraModel::kRadTan, 4), "");
  EXPECT_EQ(DistortionCountMismatch(CameraModel::kRadTan, 5), "");
  EXPECT_EQ(DistortionCountMismatch(CameraModel::kRadTan, 6),
            "camera model radtan takes 4 or 5 distortion coefficients, got 6");
  EXPECT_EQ(DistortionCountMismatch(CameraModel::kKannalaBrandt, 5),
            "camera model kannala_brandt takes 4 distortion coefficients, got "
            "5");
  EXPECT_EQ(DistortionCountMismatch(CameraModel::kPinhole, 0), "");
}

TEST(Camera, PrincipalPointUnprojectsToOpticalAxis) {
  for (CameraModel model : {CameraModel::kPinhole, CameraModel::kRadTan,
                            CameraModel::kKannalaBrandt}) {
    const Camera camera = MakeCamera(model);
    Eigen::Vector3d bearing;
    const Eigen::Vector2d principal_point(camera.intrinsics()[2],
                                          camera.intrinsics()[3]);
    ASSERT_TRUE(camera.Unproject(principal_point, &bearing));
    EXPECT_LT((bearing - Eigen::Vector3d::UnitZ()).norm(), 1e-15)
        << ToString(model);
  }
}

TEST(Camera, ImageSizeMismatchNamesTheImageAndBothSizes) {
  const Camera camera(CameraModel::kPinhole, 752, 480,
                      {450.0, 450.0, 376.0, 240.0}, {});
  EXPECT_EQ(camera.ImageSizeMismatch("a.png", 752, 480), "");
  EXPECT_EQ(camera.ImageSizeMismatch("a.png", 640, 480),
            "image 'a.png' is 640x480, the camera is 752x480");
}

}  // namespace
}  // namespace dpba
