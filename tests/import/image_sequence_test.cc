#include "import/image_sequence.h"

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/util/error.h"
#include "import/map_builder.h"
#include "tests/support/check_message.h"
#include "tests/support/temp_dir.h"

namespace dpba {
namespace importer {
namespace {

using test_support::CheckRejects;
using test_support::ScopedTempDir;

constexpr int kWidth = 32;
constexpr int kHeight = 24;

void WriteImage(const std::string& path, int width, int height) {
  ASSERT_TRUE(
      cv::imwrite(path, cv::Mat(height, width, CV_8UC1, cv::Scalar(100))));
}

TimedPose PoseAt(double timestamp, double x) {
  TimedPose pose;
  pose.timestamp = timestamp;
  pose.world_from_cam.translation = Vec3(x, 0.0, 0.0);
  return pose;
}

// The InputError message of `f`, "" when it does not throw one.
template <class F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ImageSequence, ListsImagesSortedByTimestamp) {
  ScopedTempDir dir("image_sequence_test");
  WriteImage(dir.File("2000000000.png"), kWidth, kHeight);
  WriteImage(dir.File("1000000000.jpg"), kWidth, kHeight);
  std::ofstream(dir.File("sensor.yaml")) << "ignored: 1\n";
  const std::vector<SequenceImage> images = ListImages(dir.path().string());
  ASSERT_EQ(images.size(), 2u);
  EXPECT_EQ(images[0].timestamp_ns, 1000000000);
  EXPECT_EQ(images[0].path, dir.File("1000000000.jpg"));
  EXPECT_EQ(images[1].timestamp_ns, 2000000000);
}

TEST(ImageSequence, RejectsBadFoldersNamingThem) {
  ScopedTempDir dir("image_sequence_test");
  EXPECT_NE(ErrorOf([&] {
              ListImages(dir.File("missing"));
            }).find(dir.File("missing")),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              ListImages(dir.path().string());
            }).find("no <timestamp_ns>"),
            std::string::npos);
  WriteImage(dir.File("frame_1.png"), kWidth, kHeight);
  EXPECT_NE(ErrorOf([&] {
              ListImages(dir.path().string());
            }).find(dir.File("frame_1.png")),
            std::string::npos);
}

TEST(ImageSequence, AssociatesPosesWithinTheTolerance) {
  const std::vector<SequenceImage> images = {
      {1000000000, "a.png"}, {2000000000, "b.png"}, {3000000000, "c.png"}};
  // b's pose is 0.5 ms away, c's 2 ms: only b and a pair at 1 ms.
  const std::vector<TimedPose> poses = {PoseAt(3.002, 3.0), PoseAt(2.0005, 2.0),
                                        PoseAt(1.0, 1.0)};
  AssociationOptions options;
  const std::string error =
      ErrorOf([&] { AssociatePoses(images, poses, "gt.tum", options); });
  EXPECT_EQ(error.rfind("c.png:", 0), 0u) << error;
  EXPECT_NE(error.find("gt.tum"), std::string::npos) << error;

  options.skip_images_without_pose = true;
  const Association association =
      AssociatePoses(images, poses, "gt.tum", options);
  ASSERT_EQ(association.images.size(), 2u);
  EXPECT_EQ(association.num_skipped, 1);
  EXPECT_EQ(association.images[0].image.path, "a.png");
  EXPECT_EQ(association.images[0].world_from_cam.translation.x(), 1.0);
  EXPECT_EQ(association.images[1].image.path, "b.png");
  EXPECT_EQ(association.images[1].world_from_cam.translation.x(), 2.0);

  options.max_time_difference = 0.0;
  EXPECT_TRUE(CheckRejects(options, "max_time_difference", 0.0));
}

TEST(ImageSequence, MatchesStereoImagesByTimestamp) {
  const std::vector<PosedImage> left = {{{1000000000, "l1.png"}, SE3()},
                                        {{2000000000, "l2.png"}, SE3()}};
  const std::vector<SequenceImage> right = {{1000000000, "r1.png"},
                                            {2000000000, "r2.png"}};
  const std::vector<SequenceImage> matched =
      MatchImages(left, right, 1e-3, "stereo image");
  ASSERT_EQ(matched.size(), 2u);
  EXPECT_EQ(matched[1].path, "r2.png");
  const std::string error =
      ErrorOf([&] { MatchImages(left, {right[0]}, 1e-3, "stereo image"); });
  EXPECT_EQ(error.rfind("l2.png:", 0), 0u) << error;
}

TEST(ImageSequence, RejectsAnImageOfAnotherSizeNamingIt) {
  ScopedTempDir dir("image_sequence_test");
  const Camera camera(CameraModel::kPinhole, kWidth, kHeight,
                      {20.0, 20.0, 16.0, 12.0}, {});
  WriteImage(dir.File("1.png"), kWidth, kHeight);
  WriteImage(dir.File("2.png"), kWidth + 1, kHeight);
  EXPECT_EQ(LoadGreyImage(dir.File("1.png"), camera).cols, kWidth);
  const std::string error =
      ErrorOf([&] { LoadGreyImage(dir.File("2.png"), camera); });
  EXPECT_EQ(error.rfind(dir.File("2.png") + ":", 0), 0u) << error;
  EXPECT_NE(error.find("33x24"), std::string::npos) << error;
  EXPECT_FALSE(
      ErrorOf([&] { LoadGreyImage(dir.File("3.png"), camera); }).empty());
}

TEST(ImageSequence, LoadsA16BitDepthImageAndRejectsOthersNamingThem) {
  ScopedTempDir dir("image_sequence_test");
  const Camera camera(CameraModel::kPinhole, kWidth, kHeight,
                      {20.0, 20.0, 16.0, 12.0}, {});
  ASSERT_TRUE(cv::imwrite(
      dir.File("1.png"), cv::Mat(kHeight, kWidth, CV_16UC1, cv::Scalar(5000))));
  ASSERT_TRUE(
      cv::imwrite(dir.File("2.png"),
                  cv::Mat(kHeight, kWidth + 1, CV_16UC1, cv::Scalar(5000))));
  WriteImage(dir.File("3.png"), kWidth, kHeight);  // 8-bit
  const cv::Mat depth = LoadDepthImage(dir.File("1.png"), camera);
  ASSERT_EQ(depth.type(), CV_16UC1);
  EXPECT_EQ(depth.at<uint16_t>(3, 4), 5000);
  const std::string size_error =
      ErrorOf([&] { LoadDepthImage(dir.File("2.png"), camera); });
  EXPECT_EQ(size_error.rfind(dir.File("2.png") + ":", 0), 0u) << size_error;
  EXPECT_NE(size_error.find("33x24"), std::string::npos) << size_error;
  const std::string type_error =
      ErrorOf([&] { LoadDepthImage(dir.File("3.png"), camera); });
  EXPECT_EQ(type_error.rfind(dir.File("3.png") + ":", 0), 0u) << type_error;
  EXPECT_NE(type_error.find("16-bit"), std::string::npos) << type_error;
  const std::string missing =
      ErrorOf([&] { LoadDepthImage(dir.File("4.png"), camera); });
  EXPECT_EQ(missing.rfind(dir.File("4.png") + ":", 0), 0u) << missing;
}

TEST(ObservationOptions, CheckNamesTheRejectedField) {
  std::string why;
  EXPECT_TRUE(ObservationOptions().Check(&why)) << why;
  ObservationOptions options;
  options.max_depth_difference = 0.0;
  EXPECT_TRUE(test_support::CheckRejects(options, "max_depth_difference"));
  options = ObservationOptions();
  options.max_intensity_difference = -1.0;
  EXPECT_TRUE(test_support::CheckRejects(options, "max_intensity_difference"));
  options = ObservationOptions();
  options.max_shift_px = -0.5;
  EXPECT_TRUE(test_support::CheckRejects(options, "max_shift_px"));
}

}  // namespace
}  // namespace importer
}  // namespace dpba
