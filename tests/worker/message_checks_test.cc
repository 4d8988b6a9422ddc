// What the receivers check on a message once it decodes: a worker on a
// cluster's setup (CheckClusterSetup), the master on a worker's final
// points (FinalPointsMismatch). Each case is one a fuzzed payload reaches.
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "master/worker_messages.h"
#include "tests/proto/samples.h"
#include "worker/local_solver.h"

namespace dpba {
namespace {

// SampleClusterSetup with an image for every frame, as its points and
// observations need.
proto::ClusterSetup ConsistentSetup() {
  proto::ClusterSetup setup = test_support::SampleClusterSetup(4, 6);
  setup.problem.scope.frame_needs_image.assign(4, true);
  return setup;
}

// The message of the std::invalid_argument CheckClusterSetup throws.
std::string RejectionOf(const proto::ClusterSetup& setup) {
  try {
    CheckClusterSetup(setup);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << "the setup was accepted";
  return "";
}

bool Mentions(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST(CheckClusterSetup, AcceptsAConsistentSetup) {
  EXPECT_NO_THROW(CheckClusterSetup(ConsistentSetup()));
}

TEST(CheckClusterSetup, RejectsAnObservationTargetOutOfRange) {
  proto::ClusterSetup setup = ConsistentSetup();
  setup.problem.data.observations[3].target = 4;
  const std::string error = RejectionOf(setup);
  EXPECT_TRUE(Mentions(error,
                       "cluster 3: observation 3: point out of range "
                       "or target frame out of range"))
      << error;
}

TEST(CheckClusterSetup, RejectsATargetWithoutAnImage) {
  proto::ClusterSetup setup = ConsistentSetup();
  setup.problem.scope.frame_needs_image[1] = false;
  EXPECT_TRUE(Mentions(RejectionOf(setup), "without an image"));
}

TEST(CheckClusterSetup, RejectsPerFrameAndPerPointListsOfAnotherSize) {
  proto::ClusterSetup frames = ConsistentSetup();
  frames.problem.scope.frame_needs_image.pop_back();
  EXPECT_TRUE(Mentions(RejectionOf(frames),
                       "the per-frame lists differ in size from the scope's 4 "
                       "frames"));
  proto::ClusterSetup points = ConsistentSetup();
  points.problem.scope.point_is_owned.pop_back();
  EXPECT_TRUE(Mentions(RejectionOf(points),
                       "the per-point lists differ in size from the scope's 6 "
                       "points"));
  proto::ClusterSetup weights = ConsistentSetup();
  weights.problem.scope.weights.push_back(1.0);
  EXPECT_TRUE(Mentions(RejectionOf(weights), "per-observation lists"));
}

TEST(CheckClusterSetup, RejectsMissingImageNames) {
  proto::ClusterSetup setup = ConsistentSetup();
  setup.image_names.pop_back();
  EXPECT_TRUE(
      Mentions(RejectionOf(setup), "cluster 3: 3 image names for 4 frames"));
}

TEST(CheckClusterSetup, RejectsMorePyramidLevelsThanTheCameraHas) {
  // 752x480 halves 8 times before its height is below one pixel; a billion
  // levels would be a billion level buffers.
  proto::ClusterSetup setup = ConsistentSetup();
  setup.settings.pyramid_levels = 1000000000;
  EXPECT_TRUE(Mentions(RejectionOf(setup), "Camera::AtLevel: level 999999999"));
  setup.settings.pyramid_levels = 0;
  EXPECT_TRUE(Mentions(RejectionOf(setup), "pyramid_levels 0 (>= 1)"));
}

TEST(CheckClusterSetup, RejectsSettingsThatFailTheirCheck) {
  proto::ClusterSetup setup = ConsistentSetup();
  setup.settings.local.max_iterations = 0;
  EXPECT_TRUE(Mentions(RejectionOf(setup), "the local update's settings"));
}

// Final points of clusters 0 and 2 (3 and 2 owned points) in a map of 10
// points and 5 frames.
proto::FinalPoints FittingFinalPoints() {
  return test_support::SampleFittingFinalPoints({0, 2}, {3, 0, 2}, 5);
}

std::string FinalPointsMismatchOf(const proto::FinalPoints& points) {
  return FinalPointsMismatch(points, {0, 2}, {3, 0, 2}, 10, 5);
}

TEST(FinalPointsMismatch, AcceptsFittingPoints) {
  EXPECT_EQ(FinalPointsMismatchOf(FittingFinalPoints()), "");
}

TEST(FinalPointsMismatch, NamesAPointOutOfRange) {
  proto::FinalPoints points = FittingFinalPoints();
  points.clusters[1].points[1] = 10;
  EXPECT_EQ(FinalPointsMismatchOf(points),
            "cluster 2: final point 10 out of range");
}

TEST(FinalPointsMismatch, NamesANonFiniteInverseDistance) {
  proto::FinalPoints points = FittingFinalPoints();
  points.clusters[0].inv_dist[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(FinalPointsMismatchOf(points),
            "cluster 0: point 2 has no finite positive inverse distance or "
            "intensity after the refit");
  points.clusters[0].inv_dist[2] = -0.5;
  EXPECT_NE(FinalPointsMismatchOf(points), "");
}

TEST(FinalPointsMismatch, NamesANonFinitePartitionFrame) {
  proto::FinalPoints points = FittingFinalPoints();
  points.clusters[1].partition_frame_values[0][4] =
      std::numeric_limits<double>::infinity();
  EXPECT_EQ(FinalPointsMismatchOf(points),
            "cluster 2: frame " +
                std::to_string(points.clusters[1].partition_frames[0]) +
                " is not finite after the local update");
}

TEST(FinalPointsMismatch, NamesACountThatDoesNotFit) {
  proto::FinalPoints points = FittingFinalPoints();
  points.clusters[0].host_intensity.pop_back();
  EXPECT_EQ(FinalPointsMismatchOf(points),
            "cluster 0 sent 3 points, 3 inverse distances and 2 intensities "
            "for the 3 points it owns");
}

}  // namespace
}  // namespace dpba
