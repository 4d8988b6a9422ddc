#include "tools/import/stereo_map.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "tests/support/check_message.h"

namespace dpba {
namespace importer {
namespace {

using test_support::CheckRejects;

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
}

TEST(PoseDriftOptions, CheckRejectsNegativeSigmas) {
  PoseDriftOptions options;
  options.rotation_sigma_deg = -0.1;
  EXPECT_TRUE(CheckRejects(options, "rotation_sigma_deg", -0.1));
  options = PoseDriftOptions();
  options.translation_sigma = -0.1;
  EXPECT_TRUE(CheckRejects(options, "translation_sigma", -0.1));
  options = PoseDriftOptions();
  options.frame_rotation_sigma_deg = -0.1;
  EXPECT_TRUE(CheckRejects(options, "frame_rotation_sigma_deg", -0.1));
  options = PoseDriftOptions();
  options.frame_translation_sigma = -0.1;
  EXPECT_TRUE(CheckRejects(options, "frame_translation_sigma", -0.1));
  options = PoseDriftOptions();
  options.seed = -1;
  EXPECT_TRUE(CheckRejects(options, "seed", -1));
  StereoMapOptions stereo_map;
  stereo_map.drift.frame_translation_sigma = -0.1;
  EXPECT_TRUE(CheckRejects(stereo_map, "frame_translation_sigma", -0.1));
}

// With depth images, a depth scale that CheckDepthScale rejects fails before
// any file is read.
TEST(BuildStereoMap, RejectsABadDepthScaleFirst) {
  StereoSequence sequence;
  sequence.left_images = "missing/cam0";
  sequence.left_calibration = "missing/cam0/sensor.yaml";
  sequence.depth_images = "missing/depth";
  sequence.poses = "missing/poses.tum";
  for (const double scale :
       {0.0, -5000.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    sequence.depth_scale = scale;
    EXPECT_THROW(BuildStereoMap(sequence, StereoMapOptions()),
                 std::invalid_argument)
        << scale;
  }
}

}  // namespace
}  // namespace importer
}  // namespace dpba
