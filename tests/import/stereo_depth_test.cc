#include "import/stereo_depth.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "common/map/trajectory.h"
#include "import/euroc_calibration.h"
#include "import/image_sequence.h"
#include "tests/support/check_message.h"
#include "tests/support/euroc_data.h"

namespace dpba {
namespace importer {
namespace {

using test_support::CheckRejects;
using test_support::kEurocDir;

// A reprojected stereo point lands on its pixel to this, px (the camera's
// unprojection is exact to about 1e-10 px).
constexpr double kReprojectionTol = 1e-6;
constexpr double kDistanceRelTol = 1e-9;
// At least this share of the selected pixels gets a depth on EuRoC.
constexpr double kMinDepthCoverage = 0.6;
// The Vicon room is a few metres wide.
constexpr double kMinMedianDepth = 0.5;
constexpr double kMaxMedianDepth = 10.0;
constexpr double kMaxPairBaseline = 0.3;  // m, keyframe pairs compared
// Median of |distance_A->B - distance_B| / distance_B over the compared
// points: measured 0.0101 with the default options (9 pairs, 2267 points,
// pair medians 0.005-0.07); the bound is twice that. At the median distance
// of 3.5 m (disparity 10 px on the rectified rig) 1 % is a disparity error
// of 0.1 px.
constexpr double kMaxMedianRelativeDifference = 0.02;
constexpr int kPointsPerKeyframe = 400;

// The EuRoC V1_01 cameras and stereo extrinsic (sensor.yaml), rounded.
Camera EurocLeft() {
  return Camera(CameraModel::kRadTan, 752, 480,
                {458.654, 457.296, 367.215, 248.375},
                {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05});
}
Camera EurocRight() {
  return Camera(CameraModel::kRadTan, 752, 480,
                {457.587, 456.134, 379.999, 255.238},
                {-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05});
}
SE3 EurocRightFromLeft() {
  return SE3(ExpSO3(Vec3(0.0037, -0.0047, -0.0003)),
             Vec3(-0.1101, 0.0004, -0.0009));
}

TEST(StereoDepth, OptionsCheckNamesTheField) {
  StereoDepthOptions options;
  std::string why;
  EXPECT_TRUE(options.Check(&why)) << why;
  options.num_disparities = 40;
  EXPECT_TRUE(CheckRejects(options, "num_disparities", 40));
  options = StereoDepthOptions();
  options.block_size = 4;
  EXPECT_TRUE(CheckRejects(options, "block_size", 4));
  options = StereoDepthOptions();
  options.max_left_right_difference = -1.0;
  EXPECT_TRUE(CheckRejects(options, "max_left_right_difference", -1.0));
}

// The stereo point of a pixel lies on the pixel's bearing: projected with
// the calibrated camera it lands on the pixel, and Unproject / inv_dist
// (docs/map_format.md, points.csv) gives it back.
TEST(StereoDepth, PointOfAPixelReprojectsToThePixel) {
  const Camera left = EurocLeft();
  const StereoRig rig(left, EurocRight(), EurocRightFromLeft(),
                      StereoDepthOptions());
  EXPECT_NEAR(rig.baseline(), EurocRightFromLeft().translation.norm(), 1e-9);
  constexpr float kDisparity = 20.0f;
  const cv::Mat disparity(left.height(), left.width(), CV_32F,
                          cv::Scalar(kDisparity));
  int num_points = 0;
  for (int v = 10; v < left.height(); v += 47) {
    for (int u = 10; u < left.width(); u += 53) {
      const Vec2 uv(u, v);
      const std::optional<Vec3> point = rig.PointAt(disparity, uv);
      if (!point) continue;
      ++num_points;
      Vec2 projected;
      ASSERT_TRUE(left.Project(*point, &projected));
      EXPECT_NEAR((projected - uv).norm(), 0.0, kReprojectionTol)
          << uv.transpose();
      const std::optional<double> inv_dist =
          StereoPairDepth(rig, disparity).InverseDistanceAt(uv);
      ASSERT_TRUE(inv_dist);
      Vec3 bearing;
      ASSERT_TRUE(left.Unproject(uv, &bearing));
      EXPECT_NEAR((bearing / *inv_dist - *point).norm(), 0.0,
                  kDistanceRelTol * point->norm());
      // Not the inverse z-depth: the distance exceeds z off the axis.
      EXPECT_GE(1.0 / *inv_dist, point->z());
    }
  }
  // Most of the grid maps into the rectified image (alpha 0 crops the rest).
  EXPECT_GT(num_points, 100);
  // A pixel without disparity has no point.
  const cv::Mat none(left.height(), left.width(), CV_32F, cv::Scalar(0.0f));
  EXPECT_FALSE(rig.PointAt(none, Vec2(376.0, 240.0)));
}

double Median(std::vector<double> values) {
  if (values.empty()) return std::nan("");
  std::nth_element(values.begin(), values.begin() + values.size() / 2,
                   values.end());
  return values[values.size() / 2];
}

// The EuRoC keyframes with ground-truth poses, their stereo partners and
// the rig, read once.
class EurocStereo : public ::testing::Test {
 protected:
  void SetUp() override {
    DPBA_SKIP_WITHOUT_EUROC_DATA();
    left_ = ReadEurocCamera((kEurocDir / "cam0" / "sensor.yaml").string());
    right_ = ReadEurocCamera((kEurocDir / "cam1" / "sensor.yaml").string());
    const std::string gt_file = (kEurocDir / "groundtruth_cam0.tum").string();
    AssociationOptions association_options;
    association_options.skip_images_without_pose = true;
    frames_ = AssociatePoses(ListImages((kEurocDir / "cam0").string()),
                             ReadTum(gt_file), gt_file, association_options)
                  .images;
    right_images_ =
        MatchImages(frames_, ListImages((kEurocDir / "cam1").string()),
                    association_options.max_time_difference, "stereo image");
    rig_ = std::make_unique<StereoRig>(
        left_.camera, right_.camera,
        RightFromLeft(left_, "cam0", right_, "cam1"), StereoDepthOptions());
  }

  struct KeyframeDepth {
    cv::Mat image;
    cv::Mat disparity;
  };
  const KeyframeDepth& Depth(size_t frame) {
    auto it = depth_.find(frame);
    if (it == depth_.end()) {
      KeyframeDepth depth;
      depth.image = LoadGreyImage(frames_[frame].image.path, left_.camera);
      depth.disparity = rig_->ComputeDisparity(
          depth.image, LoadGreyImage(right_images_[frame].path, right_.camera));
      it = depth_.emplace(frame, depth).first;
    }
    return it->second;
  }
  KeyframePoints Points(size_t frame) {
    PointSelectionOptions options;
    options.num_points = kPointsPerKeyframe;
    const KeyframeDepth& depth = Depth(frame);
    return SelectPointsWithDepth(
        depth.image, StereoPairDepth(*rig_, depth.disparity), options, frame);
  }

  EurocCamera left_, right_;
  std::vector<PosedImage> frames_;
  std::vector<SequenceImage> right_images_;
  std::unique_ptr<StereoRig> rig_;
  std::map<size_t, KeyframeDepth> depth_;
};

TEST_F(EurocStereo, MostSelectedPointsGetAPlausibleDepth) {
  ASSERT_EQ(frames_.size(), 99u);
  std::printf(
      "rectified focal %.1f px, baseline %.4f m, nearest %.2f m\n",
      rig_->focal(), rig_->baseline(),
      rig_->focal() * rig_->baseline() / StereoDepthOptions().num_disparities);
  for (size_t frame : {size_t{10}, size_t{50}, size_t{90}}) {
    const KeyframePoints points = Points(frame);
    ASSERT_GT(points.num_selected, kPointsPerKeyframe / 2);
    const double coverage =
        static_cast<double>(points.points.size()) / points.num_selected;
    std::vector<double> distances;
    for (const DepthPoint& p : points.points) {
      distances.push_back(1.0 / p.inv_dist);
    }
    const double median = Median(distances);
    const std::string tag = "keyframe_" + std::to_string(frame);
    RecordProperty(tag + "_depth_coverage", std::to_string(coverage));
    RecordProperty(tag + "_median_distance_m", std::to_string(median));
    std::printf("%s: %d selected, coverage %.3f, median distance %.3f m\n",
                tag.c_str(), points.num_selected, coverage, median);
    EXPECT_GE(coverage, kMinDepthCoverage) << tag;
    EXPECT_GT(median, kMinMedianDepth) << tag;
    EXPECT_LT(median, kMaxMedianDepth) << tag;
  }
}

// A point of keyframe A with its stereo depth, moved into keyframe B by the
// ground-truth poses, must meet B's own stereo depth at its pixel there.
TEST_F(EurocStereo, DepthAgreesAcrossNearbyKeyframes) {
  std::vector<std::pair<size_t, size_t>> pairs;
  for (size_t a = 0; a < frames_.size(); ++a) {
    for (size_t b = a + 1; b < frames_.size(); ++b) {
      const double baseline = (frames_[a].world_from_cam.translation -
                               frames_[b].world_from_cam.translation)
                                  .norm();
      if (baseline < kMaxPairBaseline) pairs.push_back({a, b});
    }
  }
  std::printf("%zu pairs within %.2f m\n", pairs.size(), kMaxPairBaseline);
  ASSERT_GE(pairs.size(), 5u);
  const Camera& camera = left_.camera;
  std::vector<double> differences;
  int num_projected = 0;
  for (size_t k = 0; k < pairs.size();
       k += std::max<size_t>(1, pairs.size() / 8)) {
    const auto [a, b] = pairs[k];
    const SE3 b_from_a =
        frames_[b].world_from_cam.Inverse() * frames_[a].world_from_cam;
    std::vector<double> pair_differences;
    for (const DepthPoint& p : Points(a).points) {
      Vec3 bearing;
      ASSERT_TRUE(camera.Unproject(p.uv, &bearing));
      const Vec3 point_b = b_from_a * (bearing / p.inv_dist);
      Vec2 uv_b;
      if (!camera.Project(point_b, &uv_b) || !camera.IsInImage(uv_b, 4.0)) {
        continue;
      }
      ++num_projected;
      const std::optional<Vec3> measured =
          rig_->PointAt(Depth(b).disparity, uv_b);
      if (!measured) continue;
      pair_differences.push_back(std::abs(point_b.norm() - measured->norm()) /
                                 measured->norm());
    }
    std::printf("pair %zu-%zu: %zu compared, median %.4f\n", a, b,
                pair_differences.size(), Median(pair_differences));
    differences.insert(differences.end(), pair_differences.begin(),
                       pair_differences.end());
  }
  const double median = Median(differences);
  std::printf("all: %zu compared of %d projected, median %.4f\n",
              differences.size(), num_projected, median);
  RecordProperty("median_relative_depth_difference", std::to_string(median));
  EXPECT_GT(differences.size(), num_projected / 2);
  EXPECT_LT(median, kMaxMedianRelativeDifference);
}

}  // namespace
}  // namespace importer
}  // namespace dpba
