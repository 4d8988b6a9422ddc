#include "import/map_builder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/util/error.h"
#include "import/image_sequence.h"
#include "import/keyframe_selection.h"
#include "tests/support/check_message.h"
#include "tests/support/temp_dir.h"

namespace dpba {
namespace importer {
namespace {

using test_support::CheckRejects;

constexpr int kWidth = 640;
constexpr int kHeight = 480;

Camera PinholeCamera() {
  return Camera(CameraModel::kPinhole, kWidth, kHeight,
                {500.0, 500.0, 319.5, 239.5}, {});
}

// A keyframe at the origin with points on a 5 x 5 grid at 2 m, grey level
// 100 at each.
KeyframeReference GridReference(const Camera& camera) {
  KeyframeReference reference;
  for (int x = -2; x <= 2; ++x) {
    for (int y = -2; y <= 2; ++y) {
      const Vec3 point(0.2 * x, 0.2 * y, 2.0);
      Vec2 uv;
      EXPECT_TRUE(camera.Project(point, &uv));
      reference.uv.push_back(uv);
      reference.intensity.push_back(100.0f);
      reference.point_cam.push_back(point);
    }
  }
  return reference;
}

Image UniformImage(double grey) {
  return Image(cv::Mat(kHeight, kWidth, CV_8UC1, cv::Scalar(grey)));
}

TEST(KeyframeSelection, TranslationFlowLeavesOutTheRotation) {
  const Camera camera = PinholeCamera();
  const KeyframeReference reference = GridReference(camera);
  // A sideways step of 0.1 m moves every point at 2 m by 25 px, with and
  // without rotation.
  SE3 cam_from_world;
  cam_from_world.translation = Vec3(0.1, 0.0, 0.0);
  FrameMotion motion =
      MeasureMotion(reference, cam_from_world, UniformImage(100), camera);
  EXPECT_EQ(motion.num_points, 25);
  EXPECT_NEAR(motion.flow_px, 25.0, 1e-9);
  EXPECT_NEAR(motion.translation_flow_px, 25.0, 1e-9);
  EXPECT_NEAR(motion.log_brightness_change, 0.0, 1e-6);
  // A pure rotation has no translation flow.
  cam_from_world = SE3();
  cam_from_world.rotation = ExpSO3(Vec3(0.0, 0.05, 0.0));
  motion = MeasureMotion(reference, cam_from_world, UniformImage(200), camera);
  EXPECT_GT(motion.flow_px, 20.0);
  EXPECT_NEAR(motion.translation_flow_px, 0.0, 1e-9);
  EXPECT_NEAR(motion.log_brightness_change, std::log(2.0), 1e-6);
}

TEST(KeyframeSelection, DsoWeightedSumOfFlowsAndBrightness) {
  const Camera camera = PinholeCamera();
  const KeyframeSelectionOptions options;
  FrameMotion motion;
  motion.num_points = 10;
  motion.translation_flow_px = 0.9 * options.max_translation_flow_px;
  EXPECT_FALSE(PassesKeyframeThreshold(motion, options, camera));
  motion.flow_px = 0.2 * options.max_flow_px;  // the terms add up
  EXPECT_TRUE(PassesKeyframeThreshold(motion, options, camera));
  motion = FrameMotion();
  motion.num_points = 10;
  motion.log_brightness_change = -1.1 * options.max_log_brightness_change;
  EXPECT_TRUE(PassesKeyframeThreshold(motion, options, camera));
  // The flows are taken relative to a 640x480 image: in an image twice as
  // large the same flow is half the motion.
  const Camera large(CameraModel::kPinhole, 2 * kWidth, 2 * kHeight,
                     {1000.0, 1000.0, 639.5, 479.5}, {});
  motion = FrameMotion();
  motion.num_points = 10;
  motion.flow_px = 1.5 * options.max_flow_px;
  EXPECT_TRUE(PassesKeyframeThreshold(motion, options, camera));
  EXPECT_FALSE(PassesKeyframeThreshold(motion, options, large));
  // No point of the last keyframe left in view: a new keyframe.
  EXPECT_TRUE(PassesKeyframeThreshold(FrameMotion(), options, camera));
}

TEST(KeyframeSelection, OptionsCheck) {
  std::string why;
  EXPECT_TRUE(KeyframeSelectionOptions().Check(&why)) << why;
  KeyframeSelectionOptions options;
  options.every = -1;
  EXPECT_TRUE(CheckRejects(options, "every", -1));
  options = KeyframeSelectionOptions();
  options.max_flow_px = 0.0;
  EXPECT_TRUE(CheckRejects(options, "max_flow_px", 0.0));
  options = KeyframeSelectionOptions();
  options.max_translation_flow_px = -1.0;
  EXPECT_TRUE(CheckRejects(options, "max_translation_flow_px", -1.0));
  options = KeyframeSelectionOptions();
  options.max_log_brightness_change = 0.0;
  EXPECT_TRUE(CheckRejects(options, "max_log_brightness_change", 0.0));
  MapBuilderOptions map;
  map.observations.max_per_point = -1;
  EXPECT_TRUE(CheckRejects(map, "max_per_point", -1));
}

// A textured plane 2 m in front of a camera moving sideways, with a depth
// image per frame: a small RGB-D sequence in the folder layout.
class PlaneSequence : public ::testing::Test {
 protected:
  void SetUp() override {
    const Camera camera = PinholeCamera();
    cv::Mat texture(kHeight * 2, kWidth * 2, CV_8UC1);
    cv::RNG rng(3);
    rng.fill(texture, cv::RNG::UNIFORM, 0, 255);
    cv::GaussianBlur(texture, texture, cv::Size(0, 0), 2.0);
    sequence_.camera = camera;
    sequence_.depth_source = DepthSource::kDepthImages;
    sequence_.depth_scale = 5000.0;
    for (int k = 0; k < kFrames; ++k) {
      const double x = kStep * k;  // m
      // The plane's texture shifted by the camera's motion (500 px/m at 2 m
      // is 250 px per m).
      const int shift = static_cast<int>(std::lround(250.0 * x));
      const cv::Mat image =
          texture(cv::Rect(shift, kHeight / 2, kWidth, kHeight)).clone();
      const std::string name = std::to_string(k + 1) + "000000000";
      ASSERT_TRUE(cv::imwrite(dir_.File(name + ".png"), image));
      ASSERT_TRUE(cv::imwrite(
          dir_.File(name + "_depth.png"),
          cv::Mat(kHeight, kWidth, CV_16UC1, cv::Scalar(2.0 * 5000.0))));
      SequenceFrame frame;
      frame.timestamp_ns = (k + 1) * 1000000000LL;
      frame.image = dir_.File(name + ".png");
      frame.depth = dir_.File(name + "_depth.png");
      frame.world_from_cam.translation = Vec3(x, 0.0, 0.0);
      sequence_.frames.push_back(frame);
    }
  }

  static constexpr int kFrames = 12;
  static constexpr double kStep = 0.02;  // m per frame, 5 px of flow
  test_support::ScopedTempDir dir_{"map_builder_test"};
  Sequence sequence_;
};

TEST_F(PlaneSequence, KeyframesByTheFlowRuleOrEveryNthImage) {
  MapBuilderOptions options;
  options.loops.enabled = false;
  options.points.num_points = 100;
  options.keyframes.every = 1;
  EXPECT_EQ(ReadKeyframes(sequence_, options).map.frames.size(), 12u);
  options.keyframes.every = 5;
  const ImportedMap every_fifth = ReadKeyframes(sequence_, options);
  ASSERT_EQ(every_fifth.map.frames.size(), 3u);  // images 0, 5, 10
  EXPECT_EQ(every_fifth.map.frames[1].timestamp, 6.0);
  EXPECT_EQ(every_fifth.num_images, 12);
  // 5 px per image without rotation: a keyframe once the translation flow
  // passes 12 px, every 3rd image.
  options.keyframes.every = 0;
  options.keyframes.max_translation_flow_px = 12.0;
  options.keyframes.max_flow_px = 1e6;
  const ImportedMap by_flow = ReadKeyframes(sequence_, options);
  ASSERT_EQ(by_flow.map.frames.size(), 4u);
  EXPECT_EQ(by_flow.map.frames[1].timestamp, 4.0);
  EXPECT_TRUE(by_flow.map.observations.empty());
}

TEST_F(PlaneSequence, ObservationsPerPointAreBoundedNearestViewpointFirst) {
  MapBuilderOptions options;
  options.loops.enabled = false;
  options.points.num_points = 100;
  options.keyframes.every = 1;
  options.observations.max_per_point = 0;
  ImportedMap all = ReadKeyframes(sequence_, options);
  ConnectKeyframes(options, &all);
  options.observations.max_per_point = 3;
  ImportedMap bounded = ReadKeyframes(sequence_, options);
  ConnectKeyframes(options, &bounded);
  ASSERT_GT(all.map.observations.size(), 3 * all.map.points.size() / 2);
  EXPECT_EQ(bounded.observations.rejected_bound +
                static_cast<int64_t>(bounded.map.observations.size()),
            static_cast<int64_t>(all.map.observations.size()));
  // Each point keeps its targets nearest in viewpoint: on a sideways path,
  // the keyframes nearest its host.
  // Each point keeps its targets nearest in viewpoint: on a sideways path
  // past a plane, the keyframes nearest its host of all it had.
  const auto distances_to_host = [](const Map& map) {
    std::map<PointId, std::vector<int>> distances;
    for (const Observation& observation : map.observations) {
      distances[observation.point].push_back(static_cast<int>(std::abs(
          observation.target - map.PointById(observation.point).host)));
    }
    for (auto& [point, point_distances] : distances) {
      std::sort(point_distances.begin(), point_distances.end());
    }
    return distances;
  };
  const auto all_distances = distances_to_host(all.map);
  for (const auto& [point, distances] : distances_to_host(bounded.map)) {
    const std::vector<int>& unbounded = all_distances.at(point);
    ASSERT_LE(distances.size(), 3u);
    EXPECT_EQ(distances.size(), std::min<size_t>(3, unbounded.size()));
    EXPECT_LE(distances.back(), unbounded[distances.size() - 1]) << point;
  }
}

// With depth images, a depth scale that CheckDepthScale rejects fails before
// any file is read.
TEST(ReadFolderSequence, RejectsABadDepthScaleFirst) {
  FolderSequence folders;
  folders.left_images = "missing/cam0";
  folders.left_calibration = "missing/cam0/sensor.yaml";
  folders.depth_images = "missing/depth";
  folders.poses = "missing/poses.tum";
  for (const double scale :
       {0.0, -5000.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    folders.depth_scale = scale;
    EXPECT_THROW(ReadFolderSequence(folders, AssociationOptions()),
                 std::invalid_argument)
        << scale;
  }
}

}  // namespace
}  // namespace importer
}  // namespace dpba
