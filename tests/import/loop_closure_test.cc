#include "import/loop_closure.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "import/image_sequence.h"
#include "import/map_builder.h"
#include "tests/support/check_message.h"
#include "tests/support/euroc_data.h"

namespace dpba {
namespace importer {
namespace {

using test_support::CheckRejects;
using test_support::kEurocDir;

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

// PnP on exact correspondences recovers the pose to this (rad, m).
constexpr double kExactRotationTol = 1e-6;
constexpr double kExactTranslationTol = 1e-6;
// EuRoC V1_01 at ground-truth poses, default options: 105 candidates, none
// co-visible, 7 beyond the bound per keyframe, 98 measured, 24 accepted (3
// more were rejected by the alignment). Their errors against
// the ground-truth relative pose measured at most 1.88 deg and 0.098 m,
// medians 0.69 deg and 0.053 m (the PnP poses alone: 27 accepted, at most
// 5.71 deg and 0.204 m, medians 1.14 deg and 0.078 m); the bounds are about
// twice these.
constexpr double kMaxRotationErrorDeg = 4.0;
constexpr double kMaxTranslationError = 0.2;  // m
constexpr double kMaxMedianRotationErrorDeg = 1.4;
constexpr double kMaxMedianTranslationError = 0.11;  // m
constexpr int kMinAccepted = 15;

// The EuRoC V1_01 left camera (sensor.yaml), rounded.
Camera EurocLeft() {
  return Camera(CameraModel::kRadTan, 752, 480,
                {458.654, 457.296, 367.215, 248.375},
                {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05});
}

double RotationErrorDeg(const SE3& a, const SE3& b) {
  return LogSO3(a.rotation.conjugate() * b.rotation).norm() * kRadToDeg;
}

double Median(std::vector<double> values) {
  std::nth_element(values.begin(), values.begin() + values.size() / 2,
                   values.end());
  return values[values.size() / 2];
}

TEST(LoopClosure, OptionsCheckNamesTheField) {
  LoopClosureOptions options;
  std::string why;
  EXPECT_TRUE(options.Check(&why)) << why;
  options.candidates.min_index_gap = 0;
  EXPECT_TRUE(CheckRejects(options, "min_index_gap", 0));
  options = LoopClosureOptions();
  options.candidates.max_shared_observations = -2;
  EXPECT_TRUE(CheckRejects(options, "max_shared_observations", -2));
  options = LoopClosureOptions();
  options.measurement.ratio = 1.5;
  EXPECT_TRUE(CheckRejects(options, "ratio", 1.5));
  options = LoopClosureOptions();
  options.measurement.min_inliers = 3;
  EXPECT_TRUE(CheckRejects(options, "min_inliers", 3));
  options = LoopClosureOptions();
  options.alignment.min_inlier_fraction = 1.5;
  EXPECT_TRUE(CheckRejects(options, "min_inlier_fraction", 1.5));
  options = LoopClosureOptions();
  options.alignment.pyramid_levels = 0;
  EXPECT_TRUE(CheckRejects(options, "pyramid_levels", 0));
}

// A map of keyframes 100, 101, ... at `world_from_cam`, without points.
Map KeyframesAt(const std::vector<SE3>& world_from_cam) {
  Map map;
  map.camera =
      Camera(CameraModel::kPinhole, 320, 240, {300.0, 300.0, 159.5, 119.5}, {});
  for (size_t k = 0; k < world_from_cam.size(); ++k) {
    Frame frame;
    frame.id = 100 + static_cast<FrameId>(k);
    frame.cam_from_world = world_from_cam[k].Inverse();
    map.frames.push_back(frame);
  }
  map.RebuildIndex();
  return map;
}

// `count` observations between the keyframes at positions i and j: one
// point each, hosted in i and seen in j, or (the smaller half) hosted in j
// and seen in i.
void AddSharedObservations(size_t i, size_t j, int count, Map* map) {
  for (int n = 0; n < count; ++n) {
    const bool hosted_in_i = n % 2 == 0;
    Point point;
    point.id = 5000 + static_cast<PointId>(map->points.size());
    point.host = map->frames[hosted_in_i ? i : j].id;
    point.uv_host = Vec2(160.0, 120.0);
    point.inv_dist_host = 0.5;
    map->points.push_back(point);
    map->observations.push_back(
        {point.id, map->frames[hosted_in_i ? j : i].id});
  }
  map->RebuildIndex();
}

// Keyframes 1 cm apart on a line: every pair 10 or more apart is near.
std::vector<SE3> OnALine(size_t num_keyframes) {
  std::vector<SE3> world_from_cam(num_keyframes);
  for (size_t k = 0; k < num_keyframes; ++k) {
    world_from_cam[k].translation = Vec3(0.01 * k, 0.0, 0.0);
  }
  return world_from_cam;
}

// Candidates need the index gap, near centres and near optical axes; the
// cap keeps the nearest.
TEST(LoopClosure, CandidatesFollowTheInitialPoses) {
  std::vector<SE3> world_from_cam = OnALine(30);
  // Frame 25 looks sideways, frame 29 is far away.
  world_from_cam[25].rotation = ExpSO3(Vec3(0.0, 1.0, 0.0));
  world_from_cam[29].translation = Vec3(5.0, 0.0, 0.0);
  const ObservationGraph observations(KeyframesAt(world_from_cam));
  LoopCandidateOptions options;
  options.max_per_keyframe = 0;
  LoopReport report;
  const auto pairs =
      FindLoopCandidates(world_from_cam, observations, options, &report);
  for (const auto& [i, j] : pairs) {
    EXPECT_GE(j - i, 10u);
    EXPECT_NE(i, 25u);
    EXPECT_NE(j, 25u);
    EXPECT_NE(j, 29u);
  }
  // i in [0, 18], j in [i + 10, 28] without 25.
  size_t expected = 0;
  for (size_t i = 0; i < 29; ++i) {
    for (size_t j = i + 10; j < 29; ++j) expected += (i != 25 && j != 25);
  }
  EXPECT_EQ(pairs.size(), expected);
  EXPECT_EQ(report.num_candidates, static_cast<int>(expected));
  EXPECT_EQ(report.num_covisible, 0);
  EXPECT_EQ(report.num_over_per_keyframe, 0);
  options.max_per_keyframe = 1;
  const auto capped =
      FindLoopCandidates(world_from_cam, observations, options, &report);
  std::vector<int> count(world_from_cam.size(), 0);
  for (const auto& [i, j] : capped) {
    EXPECT_LE(++count[i], 1);
    EXPECT_LE(++count[j], 1);
  }
  // The nearest pair of frame 0 is taken first.
  ASSERT_FALSE(capped.empty());
  EXPECT_EQ(capped.front(), std::make_pair(size_t{0}, size_t{10}));
  EXPECT_EQ(report.num_over_per_keyframe,
            static_cast<int>(expected - capped.size()));
  EXPECT_THROW(FindLoopCandidates(OnALine(29), observations, options),
               std::invalid_argument);
}

// A pair that shares more than max_shared_observations, counted both ways,
// is skipped; one that shares as many is measured.
TEST(LoopClosure, CovisiblePairsAreSkipped) {
  const std::vector<SE3> world_from_cam = OnALine(30);
  Map map = KeyframesAt(world_from_cam);
  LoopCandidateOptions options;
  options.max_shared_observations = 20;
  options.max_per_keyframe = 0;
  // 11 points of 0 seen in 10 and 10 of 10 seen in 0, more than 20 only
  // together; 20 between 1 and 11.
  AddSharedObservations(0, 10, 21, &map);
  AddSharedObservations(1, 11, 20, &map);
  const ObservationGraph observations(map);
  LoopReport report;
  const auto pairs =
      FindLoopCandidates(world_from_cam, observations, options, &report);
  const auto has = [&pairs](size_t i, size_t j) {
    return std::find(pairs.begin(), pairs.end(), std::make_pair(i, j)) !=
           pairs.end();
  };
  EXPECT_FALSE(has(0, 10));
  EXPECT_TRUE(has(1, 11));
  EXPECT_TRUE(has(0, 11));
  EXPECT_EQ(report.num_covisible, 1);
  EXPECT_EQ(static_cast<int>(pairs.size()), report.num_candidates - 1);
  // -1 turns the skip off.
  options.max_shared_observations = -1;
  const auto all =
      FindLoopCandidates(world_from_cam, observations, options, &report);
  EXPECT_EQ(static_cast<int>(all.size()), report.num_candidates);
  EXPECT_EQ(report.num_covisible, 0);
}

// Skipped pairs do not use up a keyframe's share: keyframe 0 is near 10
// (co-visible) and 11, all others far apart.
TEST(LoopClosure, PerKeyframeBoundAppliesAfterTheSkip) {
  std::vector<SE3> world_from_cam(12);
  for (size_t k = 0; k < world_from_cam.size(); ++k) {
    world_from_cam[k].translation = Vec3(10.0 * k, 0.0, 0.0);
  }
  world_from_cam[0].translation = Vec3(0.0, 0.0, 0.0);
  world_from_cam[10].translation = Vec3(0.1, 0.0, 0.0);
  world_from_cam[11].translation = Vec3(0.2, 0.0, 0.0);
  Map map = KeyframesAt(world_from_cam);
  AddSharedObservations(0, 10, 50, &map);
  const ObservationGraph observations(map);
  LoopCandidateOptions options;
  options.max_shared_observations = 20;
  options.max_per_keyframe = 1;
  LoopReport report;
  EXPECT_EQ(FindLoopCandidates(world_from_cam, observations, options, &report),
            (std::vector<std::pair<size_t, size_t>>{{0, 11}}));
  EXPECT_EQ(report.num_candidates, 2);
  EXPECT_EQ(report.num_covisible, 1);
  EXPECT_EQ(report.num_over_per_keyframe, 0);
  // Without the skip the nearer (0, 10) takes keyframe 0's share.
  options.max_shared_observations = -1;
  EXPECT_EQ(FindLoopCandidates(world_from_cam, observations, options, &report),
            (std::vector<std::pair<size_t, size_t>>{{0, 10}}));
  EXPECT_EQ(report.num_covisible, 0);
  EXPECT_EQ(report.num_over_per_keyframe, 1);
}

// MeasureLoops counts the co-visibility from the map's ids and reports
// every candidate once: here none has features to match.
TEST(LoopClosure, MeasureLoopsReportAddsUp) {
  Map map = KeyframesAt(OnALine(30));
  AddSharedObservations(0, 10, 50, &map);
  AddSharedObservations(3, 15, 50, &map);
  AddSharedObservations(4, 20, 5, &map);  // few: measured or bounded out
  LoopClosureOptions options;
  options.candidates.max_shared_observations = 20;
  options.candidates.max_per_keyframe = 2;
  const std::vector<LoopFeatures> features(map.frames.size());
  const LoopReport report = MeasureLoops(features, {}, {}, options, &map);
  EXPECT_EQ(report.num_candidates, 210);  // i in [0, 19], j in [i + 10, 29]
  EXPECT_EQ(report.num_covisible, 2);
  EXPECT_GT(report.num_over_per_keyframe, 0);
  EXPECT_LE(report.num_measured, 30);  // 2 per keyframe, 2 keyframes a pair
  EXPECT_EQ(report.num_candidates, report.num_covisible +
                                       report.num_over_per_keyframe +
                                       report.num_measured);
  EXPECT_EQ(report.num_measured, report.num_accepted + report.num_rejected());
  EXPECT_EQ(report.num_too_few_matches, report.num_measured);
  EXPECT_TRUE(map.loops.empty());
}

// Points seen through a radtan camera: PnP on their exact normalised
// coordinates (Camera::Unproject of the distorted pixels) gives the pose,
// also with a share of wrong matches.
TEST(LoopClosure, PnpRecoversAKnownPoseThroughRadtan) {
  const Camera camera = EurocLeft();
  const SE3 j_from_i(ExpSO3(Vec3(0.05, -0.3, 0.1)), Vec3(0.4, -0.1, 0.2));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec3> points_i;
  std::vector<Vec2> normalised_j;
  while (points_i.size() < 200) {
    const Vec3 p(4.0 * u(rng) - 2.0, 3.0 * u(rng) - 1.5, 2.0 + 4.0 * u(rng));
    Vec2 uv;
    if (!camera.Project(j_from_i * p, &uv) || !camera.IsInImage(uv, 0.0)) {
      continue;
    }
    Vec3 bearing;
    ASSERT_TRUE(camera.Unproject(uv, &bearing));
    points_i.push_back(p);
    normalised_j.push_back(bearing.hnormalized());
  }
  // Half of the matches are wrong: every fourth swaps j's coordinates with
  // an odd-numbered one.
  for (size_t k = 0; k < points_i.size(); k += 4) {
    std::swap(normalised_j[k], normalised_j[(k + 101) % points_i.size()]);
  }
  const LoopMeasurementOptions options;
  const PnpResult result =
      SolveLoopPnp(points_i, normalised_j, camera.intrinsics()[0], options);
  ASSERT_TRUE(result.j_from_i);
  EXPECT_LT(RotationErrorDeg(*result.j_from_i, j_from_i) / kRadToDeg,
            kExactRotationTol);
  EXPECT_LT((result.j_from_i->translation - j_from_i.translation).norm(),
            kExactTranslationTol);
  EXPECT_EQ(result.num_inliers, 100);
}

TEST(LoopClosure, PnpFailsOnTooFewPoints) {
  const PnpResult result =
      SolveLoopPnp({Vec3(0, 0, 1), Vec3(1, 0, 1)}, {Vec2(0, 0), Vec2(1, 0)},
                   450.0, LoopMeasurementOptions());
  EXPECT_FALSE(result.j_from_i);
}

// A textured plane z = 2 m in front of camera i, seen by camera j: image j
// is rendered through the plane, 10 % brighter and 5 grey levels up.
struct PlaneScene {
  Camera camera{
      CameraModel::kPinhole, 320, 240, {300.0, 300.0, 159.5, 119.5}, {}};
  SE3 j_from_i{ExpSO3(Vec3(0.02, -0.05, 0.01)), Vec3(0.15, -0.03, 0.05)};
  cv::Mat image_i, image_j;
  AlignmentPoints points_i;

  PlaneScene() {
    cv::Mat noise(30, 40, CV_32F);
    cv::randu(noise, 0.0, 255.0);
    cv::Mat texture;
    cv::resize(noise, texture, cv::Size(320, 240), 0, 0, cv::INTER_CUBIC);
    cv::GaussianBlur(texture, texture, cv::Size(0, 0), 1.5);
    texture.convertTo(image_i, CV_8U);
    cv::Mat map_u(240, 320, CV_32F), map_v(240, 320, CV_32F);
    const SE3 i_from_j = j_from_i.Inverse();
    for (int v = 0; v < 240; ++v) {
      for (int u = 0; u < 320; ++u) {
        Vec3 bearing_j;
        camera.Unproject(Vec2(u, v), &bearing_j);
        // The ray's point on the plane z_i = 2.
        const Vec3 origin = i_from_j.translation;
        const Vec3 direction = i_from_j.rotation * bearing_j;
        const Vec3 x_i =
            origin + (2.0 - origin.z()) / direction.z() * direction;
        Vec2 uv_i;
        camera.Project(x_i, &uv_i);
        map_u.at<float>(v, u) = static_cast<float>(uv_i.x());
        map_v.at<float>(v, u) = static_cast<float>(uv_i.y());
      }
    }
    cv::Mat warped;
    cv::remap(texture, warped, map_u, map_v, cv::INTER_LINEAR,
              cv::BORDER_REPLICATE);
    warped.convertTo(image_j, CV_8U, 1.1, 5.0);
    for (int v = 20; v < 220; v += 7) {
      for (int u = 20; u < 300; u += 7) {
        Vec3 bearing;
        camera.Unproject(Vec2(u, v), &bearing);
        points_i.uv.emplace_back(u, v);
        points_i.inv_dist.push_back(bearing.z() / 2.0);
      }
    }
  }
};

TEST(LoopAlignment, RecoversThePoseFromAPerturbedStart) {
  const PlaneScene scene;
  const SE3 start =
      SE3(ExpSO3(Vec3(0.006, -0.005, 0.004)), Vec3(0.02, 0.015, -0.02)) *
      scene.j_from_i;
  const LoopAlignment aligned =
      AlignLoop(Image(scene.image_i), scene.points_i, scene.image_j,
                scene.camera, start, LoopAlignmentOptions());
  ASSERT_TRUE(aligned.j_from_i);
  EXPECT_LT(RotationErrorDeg(*aligned.j_from_i, scene.j_from_i), 0.02);
  EXPECT_LT((aligned.j_from_i->translation - scene.j_from_i.translation).norm(),
            2e-3);
  EXPECT_GT(aligned.inlier_fraction, 0.8);
  EXPECT_GT(aligned.rotation_change_deg, 0.3);
}

TEST(LoopAlignment, RejectsAMoveBeyondTheBound) {
  const PlaneScene scene;
  const SE3 start =
      SE3(Quat::Identity(), Vec3(0.02, 0.0, 0.0)) * scene.j_from_i;
  LoopAlignmentOptions options;
  options.max_translation_change = 0.005;
  const LoopAlignment aligned =
      AlignLoop(Image(scene.image_i), scene.points_i, scene.image_j,
                scene.camera, start, options);
  EXPECT_FALSE(aligned.j_from_i);
  EXPECT_GT(aligned.translation_change, 0.01);
}

// The loops of the EuRoC sequence at ground-truth poses agree with the
// ground-truth relative poses.
TEST(LoopClosure, EurocLoopsAgreeWithGroundTruth) {
  DPBA_SKIP_WITHOUT_EUROC_DATA();
  FolderSequence folders;
  folders.left_images = (kEurocDir / "cam0").string();
  folders.right_images = (kEurocDir / "cam1").string();
  folders.left_calibration = (kEurocDir / "cam0" / "sensor.yaml").string();
  folders.right_calibration = (kEurocDir / "cam1" / "sensor.yaml").string();
  folders.poses = (kEurocDir / "groundtruth_cam0.tum").string();
  AssociationOptions association;
  association.skip_images_without_pose = true;
  MapBuilderOptions options;
  options.keyframes.every = 1;  // the images are keyframes already
  ImportedMap imported =
      ReadKeyframes(ReadFolderSequence(folders, association), options);
  ConnectKeyframes(options, &imported);
  const LoopReport& report = imported.loops;
  const Map& map = imported.map;
  RecordProperty("candidates", report.num_candidates);
  RecordProperty("covisible", report.num_covisible);
  RecordProperty("over_per_keyframe", report.num_over_per_keyframe);
  RecordProperty("measured", report.num_measured);
  RecordProperty("accepted", report.num_accepted);
  RecordProperty("too_few_matches", report.num_too_few_matches);
  RecordProperty("pnp_failed", report.num_pnp_failed);
  RecordProperty("too_few_inliers", report.num_too_few_inliers);
  RecordProperty("alignment_rejected", report.num_alignment_rejected);
  EXPECT_EQ(
      report.num_covisible + report.num_over_per_keyframe + report.num_measured,
      report.num_candidates);
  EXPECT_EQ(report.num_accepted + report.num_rejected(), report.num_measured);
  EXPECT_EQ(map.loops.size(), static_cast<size_t>(report.num_accepted));
  EXPECT_GE(report.num_accepted, kMinAccepted);

  std::vector<double> rotation_errors_deg, translation_errors;
  for (const LoopEdge& loop : map.loops) {
    ASSERT_TRUE(loop.a_from_b);
    EXPECT_EQ(loop.a_from_b->scale, 1.0);
    const SE3 truth =
        map.frames[map.FrameIndex(loop.a)].cam_from_world *
        map.frames[map.FrameIndex(loop.b)].cam_from_world.Inverse();
    const SE3 measured(loop.a_from_b->rotation, loop.a_from_b->translation);
    const double rotation_deg = RotationErrorDeg(measured, truth);
    const double translation =
        (measured.translation - truth.translation).norm();
    EXPECT_LT(rotation_deg, kMaxRotationErrorDeg) << loop.a << "-" << loop.b;
    EXPECT_LT(translation, kMaxTranslationError) << loop.a << "-" << loop.b;
    EXPECT_GE(loop.b - loop.a,
              static_cast<FrameId>(options.loops.candidates.min_index_gap));
    rotation_errors_deg.push_back(rotation_deg);
    translation_errors.push_back(translation);
  }
  ASSERT_FALSE(map.loops.empty());
  const double median_rotation_deg = Median(rotation_errors_deg);
  const double median_translation = Median(translation_errors);
  RecordProperty("median_rotation_error_deg",
                 std::to_string(median_rotation_deg));
  RecordProperty("median_translation_error_m",
                 std::to_string(median_translation));
  EXPECT_LT(median_rotation_deg, kMaxMedianRotationErrorDeg);
  EXPECT_LT(median_translation, kMaxMedianTranslationError);
}

}  // namespace
}  // namespace importer
}  // namespace dpba
