#include "import/keyframe_depth.h"

#include <cmath>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "tests/support/cameras.h"
#include "tests/support/check_message.h"

namespace dpba {
namespace importer {
namespace {

constexpr double kTumDepthScale = 5000.0;  // values per metre
// The camera's unprojection is exact to about 1e-10 px.
constexpr double kReprojectionTol = 1e-6;
constexpr double kRelTol = 1e-12;

// A slanted plane: z from 1 m at the top left to 3.2 m at the bottom right,
// in depth values; a block of zeros (no depth) at the centre.
cv::Mat SyntheticDepth(const Camera& camera) {
  cv::Mat depth(camera.height(), camera.width(), CV_16UC1);
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) {
      const double z = 1.0 + 0.002 * u + 0.0015 * v;
      depth.at<uint16_t>(v, u) =
          static_cast<uint16_t>(std::lround(z * kTumDepthScale));
    }
  }
  depth(cv::Rect(300, 200, 40, 30)).setTo(0);
  return depth;
}

class DepthImageTest : public ::testing::TestWithParam<CameraModel> {};

// A pixel's point is its bearing (the camera's exact unprojection) scaled
// to the z-depth of the pixel's value / scale; inv_dist is 1/|X|.
TEST_P(DepthImageTest, PointIsTheBearingAtTheImagesZDepth) {
  const Camera camera = test_support::MakeCamera(GetParam());
  const cv::Mat values = SyntheticDepth(camera);
  const DepthImage depth(camera, values, kTumDepthScale);
  int num_points = 0;
  for (int v = 0; v < camera.height(); v += 37) {
    for (int u = 0; u < camera.width(); u += 41) {
      const Vec2 uv(u, v);
      const double z = values.at<uint16_t>(v, u) / kTumDepthScale;
      const std::optional<Vec3> point = depth.PointAt(uv);
      if (values.at<uint16_t>(v, u) == 0) {  // the block without depth
        EXPECT_FALSE(point) << uv.transpose();
        continue;
      }
      ASSERT_TRUE(point) << uv.transpose();
      ++num_points;
      EXPECT_NEAR(point->z(), z, kRelTol * z);
      Vec3 bearing;
      ASSERT_TRUE(camera.Unproject(uv, &bearing));
      EXPECT_NEAR(point->normalized().dot(bearing), 1.0, kRelTol);
      Vec2 projected;
      ASSERT_TRUE(camera.Project(*point, &projected));
      EXPECT_NEAR((projected - uv).norm(), 0.0, kReprojectionTol);
      const std::optional<double> inv_dist = depth.InverseDistanceAt(uv);
      ASSERT_TRUE(inv_dist);
      EXPECT_NEAR(*inv_dist, 1.0 / point->norm(), kRelTol / point->norm());
      EXPECT_NEAR(*inv_dist, bearing.z() / z, kRelTol / z);
      // Not the inverse z-depth: the distance exceeds z off the axis.
      EXPECT_GE(1.0 / *inv_dist, z - kRelTol * z);
    }
  }
  EXPECT_GT(num_points, 100);
}

TEST_P(DepthImageTest, ZeroAndOutsidePixelsHaveNoDepth) {
  const Camera camera = test_support::MakeCamera(GetParam());
  const DepthImage depth(camera, SyntheticDepth(camera), kTumDepthScale);
  EXPECT_FALSE(depth.PointAt(Vec2(320.0, 215.0)));
  EXPECT_FALSE(depth.InverseDistanceAt(Vec2(320.0, 215.0)));
  EXPECT_FALSE(depth.PointAt(Vec2(-0.6, 10.0)));
  EXPECT_FALSE(depth.PointAt(Vec2(10.0, camera.height() - 0.4)));
  // The nearest pixel: -0.4 rounds to column 0, 299.6 to the block.
  EXPECT_TRUE(depth.PointAt(Vec2(-0.4, 10.0)));
  EXPECT_TRUE(depth.PointAt(Vec2(299.4, 215.0)));
  EXPECT_FALSE(depth.PointAt(Vec2(299.6, 215.0)));
}

TEST_P(DepthImageTest, TheScaleDividesTheValues) {
  const Camera camera = test_support::MakeCamera(GetParam());
  const cv::Mat values = SyntheticDepth(camera);
  const DepthImage tum(camera, values, kTumDepthScale);
  const DepthImage millimetres(camera, values, 1000.0);
  const Vec2 uv(100.0, 50.0);
  const std::optional<Vec3> point_tum = tum.PointAt(uv);
  const std::optional<Vec3> point_mm = millimetres.PointAt(uv);
  ASSERT_TRUE(point_tum && point_mm);
  EXPECT_NEAR(point_mm->z(), values.at<uint16_t>(50, 100) / 1000.0, kRelTol);
  EXPECT_NEAR((*point_mm - 5.0 * *point_tum).norm(), 0.0,
              kRelTol * point_mm->norm());
}

INSTANTIATE_TEST_SUITE_P(RadTanAndPinhole, DepthImageTest,
                         ::testing::Values(CameraModel::kRadTan,
                                           CameraModel::kPinhole));

// The one rule of DepthImage, ReadFolderSequence and dpba_import's
// --depth_scale; the message names the field and the value.
TEST(CheckDepthScale, AcceptsOnlyAFiniteScaleAbove0) {
  std::string why;
  EXPECT_TRUE(CheckDepthScale(kTumDepthScale, &why)) << why;
  EXPECT_TRUE(CheckDepthScale(1e-3, &why)) << why;
  for (const double scale : {0.0, -0.0, -kTumDepthScale, std::nan("")}) {
    EXPECT_FALSE(CheckDepthScale(scale, &why)) << scale;
    EXPECT_TRUE(test_support::NamesFieldAndValue(why, "depth_scale", scale));
    EXPECT_NE(why.find("finite and > 0"), std::string::npos) << why;
  }
  for (const double scale : {INFINITY, -INFINITY}) {
    EXPECT_FALSE(CheckDepthScale(scale, &why)) << scale;
    EXPECT_TRUE(test_support::NamesField(why, "depth_scale"));
  }
}

TEST(DepthImage, RejectsAnImageOfAnotherTypeOrSizeAndABadScale) {
  const Camera camera = test_support::MakeCamera(CameraModel::kRadTan);
  const cv::Mat good = SyntheticDepth(camera);
  EXPECT_THROW(DepthImage(camera,
                          cv::Mat(camera.height(), camera.width(), CV_8UC1,
                                  cv::Scalar(1)),
                          kTumDepthScale),
               std::invalid_argument);
  EXPECT_THROW(DepthImage(camera, good(cv::Rect(0, 0, 100, 100)).clone(),
                          kTumDepthScale),
               std::invalid_argument);
  EXPECT_THROW(DepthImage(camera, good, 0.0), std::invalid_argument);
  EXPECT_THROW(DepthImage(camera, good, -kTumDepthScale),
               std::invalid_argument);
  EXPECT_THROW(DepthImage(camera, good, std::nan("")), std::invalid_argument);
  EXPECT_THROW(DepthImage(camera, good, INFINITY), std::invalid_argument);
}

// The selected points of a textured image keep exactly the pixels with
// depth, at their inverse distance.
TEST(DepthImage, SelectsThePointsWithDepth) {
  const Camera camera = test_support::MakeCamera(CameraModel::kRadTan);
  cv::Mat image(camera.height(), camera.width(), CV_8UC1);
  cv::randu(image, 0, 256);
  cv::Mat values = SyntheticDepth(camera);
  values.colRange(0, camera.width() / 2).setTo(0);
  const DepthImage depth(camera, values, kTumDepthScale);
  PointSelectionOptions options;
  const KeyframePoints points = SelectPointsWithDepth(image, depth, options, 1);
  ASSERT_GT(points.num_selected, options.num_points / 2);
  EXPECT_LT(points.points.size(), points.num_selected * 0.6);
  EXPECT_GT(points.points.size(), points.num_selected * 0.4);
  for (const DepthPoint& p : points.points) {
    EXPECT_GE(p.uv.x(), camera.width() / 2);
    EXPECT_EQ(p.inv_dist, *depth.InverseDistanceAt(p.uv));
  }
}

}  // namespace
}  // namespace importer
}  // namespace dpba
