#include "common/stages/pgo.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "common/map/evaluation.h"
#include "tests/support/check_message.h"

namespace dpba {
namespace {

using test_support::CheckRejects;

constexpr double kPi = 3.14159265358979323846;

// A sound PGO removes most of the drift of the scene below.
constexpr double kAteReductionFactor = 0.3;
// Corrected point distances agree with the truth to this relative error
// (the scale drift it corrects reaches 27%).
constexpr double kPointDistanceRelTol = 0.05;
// Exact trajectories and skipped stages leave the map unchanged to this.
constexpr double kUnchangedTol = 1e-9;
// Bookkeeping identities (rescaling, fixed gauge frame), relative.
constexpr double kIdentityRelTol = 1e-12;

struct SceneOptions {
  int frames_per_lap = 40;
  double radius = 4.0;                     // m
  Vec3 rotation_drift{0.0, 0.004, 0.002};  // rad per step, in the camera
  double rotation_noise = 0.001;           // rad per step, std
  double translation_noise = 0.005;        // m per step, std
  double scale_drift = 0.003;              // relative per step
  int loop_stride = 4;                     // second-lap frames with a loop
  int points_per_frame = 3;
};

struct Scene {
  Map map;
  std::vector<TimedPose> groundtruth;
  std::vector<Vec3> point_world_true;  // per entry of map.points
};

FrameId IdOfStep(int k) { return 100 + 3 * k; }

// Two laps of a circle, camera looking outwards, with ground truth G_k. The
// odometry E_k composes the true relative motions with rotation drift and
// noise, in the local units sigma_k of an accumulated scale drift. Loops
// join each loop_stride-th frame of lap two to the frame of lap one at the
// same angle and measure, as the odometry would, (R_ab, sigma_a t_ab,
// sigma_a / sigma_b). Frames are stored shuffled and with sparse ids.
Scene MakeTwoLapScene(const SceneOptions& options, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const auto noise3 = [&](double std_dev) {
    return Vec3(std_dev * normal(rng), std_dev * normal(rng),
                std_dev * normal(rng));
  };

  Scene scene;
  Map& map = scene.map;
  map.camera =
      Camera(CameraModel::kPinhole, 640, 480, {400.0, 400.0, 319.5, 239.5}, {});
  const int num_frames = 2 * options.frames_per_lap;

  std::vector<SE3> world_from_cam_true(num_frames);
  for (int k = 0; k < num_frames; ++k) {
    const double theta = 2.0 * kPi * k / options.frames_per_lap;
    const int lap = k / options.frames_per_lap;
    const Vec3 z(std::cos(theta), std::sin(theta), 0.0);
    const Vec3 y(0.0, 0.0, -1.0);
    Mat3 rotation;
    rotation << y.cross(z), y, z;
    const Vec3 center(options.radius * std::cos(theta),
                      options.radius * std::sin(theta),
                      0.3 * std::sin(3.0 * theta) + 0.1 * lap);
    world_from_cam_true[k] = SE3(Quat(rotation), center);
    scene.groundtruth.push_back({0.1 * k, world_from_cam_true[k]});
  }

  std::vector<SE3> world_from_cam_odom(num_frames);
  std::vector<double> sigma(num_frames, 1.0);
  world_from_cam_odom[0] = world_from_cam_true[0];
  for (int k = 0; k + 1 < num_frames; ++k) {
    const SE3 k_from_next =
        world_from_cam_true[k].Inverse() * world_from_cam_true[k + 1];
    const SE3 k_from_next_odom(
        k_from_next.rotation *
            ExpSO3(options.rotation_drift + noise3(options.rotation_noise)),
        sigma[k] * k_from_next.translation + noise3(options.translation_noise));
    world_from_cam_odom[k + 1] = world_from_cam_odom[k] * k_from_next_odom;
    sigma[k + 1] = sigma[k] * (1.0 + options.scale_drift);
  }

  for (int k = 0; k < num_frames; ++k) {
    Frame frame;
    frame.id = IdOfStep(k);
    frame.timestamp = 0.1 * k;
    frame.cam_from_world = world_from_cam_odom[k].Inverse();
    map.frames.push_back(frame);

    for (int j = 0; j < options.points_per_frame; ++j) {
      Point point;
      point.id = static_cast<PointId>(map.points.size());
      point.host = frame.id;
      point.uv_host =
          Vec2(20.0 + 600.0 * uniform(rng), 20.0 + 440.0 * uniform(rng));
      const double distance = 2.0 + 4.0 * uniform(rng);  // m
      point.inv_dist_host = 1.0 / (sigma[k] * distance);
      Vec3 bearing;
      EXPECT_TRUE(map.camera.Unproject(point.uv_host, &bearing));
      scene.point_world_true.push_back(world_from_cam_true[k] *
                                       (distance * bearing));
      map.points.push_back(point);
      map.observations.push_back({point.id, IdOfStep((k + 1) % num_frames)});
    }
  }

  for (int a = options.frames_per_lap; a < num_frames;
       a += options.loop_stride) {
    const int b = a - options.frames_per_lap;
    const SE3 a_from_b =
        world_from_cam_true[a].Inverse() * world_from_cam_true[b];
    map.loops.push_back(
        {IdOfStep(a), IdOfStep(b),
         Sim3(a_from_b.rotation, sigma[a] * a_from_b.translation,
              sigma[a] / sigma[b])});
  }
  // An augmentation-only edge, which PGO must ignore.
  map.loops.push_back({IdOfStep(num_frames - 1), IdOfStep(1), std::nullopt});

  std::shuffle(map.frames.begin(), map.frames.end(), rng);
  map.groundtruth = scene.groundtruth;
  map.RebuildIndex();
  return scene;
}

double Ate(const Map& map, const std::vector<TimedPose>& groundtruth,
           Sim3* groundtruth_from_estimate = nullptr) {
  const AteResult ate =
      ComputeAte(groundtruth, FrameTrajectory(map), AteOptions());
  if (groundtruth_from_estimate) {
    *groundtruth_from_estimate = ate.groundtruth_from_estimate;
  }
  return ate.rmse;
}

// World position of a point: world_from_cam of its host times its
// bearing / inv_dist_host.
Vec3 PointWorld(const Map& map, const Point& point) {
  Vec3 bearing;
  EXPECT_TRUE(map.camera.Unproject(point.uv_host, &bearing));
  const Frame& host = map.frames[map.FrameIndex(point.host)];
  return host.cam_from_world.Inverse() * (bearing / point.inv_dist_host);
}

double PoseDistance(const SE3& x, const SE3& y) {
  return x.rotation.angularDistance(y.rotation) +
         (x.translation - y.translation).norm();
}

void ExpectMapsEqual(const Map& expected, const Map& actual, double tol) {
  ASSERT_EQ(expected.frames.size(), actual.frames.size());
  for (size_t i = 0; i < expected.frames.size(); ++i) {
    EXPECT_LE(PoseDistance(expected.frames[i].cam_from_world,
                           actual.frames[i].cam_from_world),
              tol)
        << "frame " << expected.frames[i].id;
  }
  ASSERT_EQ(expected.points.size(), actual.points.size());
  for (size_t p = 0; p < expected.points.size(); ++p) {
    EXPECT_NEAR(expected.points[p].inv_dist_host,
                actual.points[p].inv_dist_host,
                tol * expected.points[p].inv_dist_host)
        << "point " << expected.points[p].id;
  }
}

TEST(PoseGraphOptimization, ReducesAteOfDriftedTwoLapTrajectory) {
  Scene scene = MakeTwoLapScene(SceneOptions(), 7);
  const double ate_before = Ate(scene.map, scene.groundtruth);

  const PgoResult result = RunPoseGraphOptimization(PgoOptions(), &scene.map);
  const double ate_after = Ate(scene.map, scene.groundtruth);
  std::cout << "ATE before PGO " << ate_before << " m, after " << ate_after
            << " m; cost " << result.initial_sum_of_squares << " -> "
            << result.final_sum_of_squares << " in " << result.iterations
            << " iterations\n";

  ASSERT_TRUE(result.ran) << result.skipped_reason;
  EXPECT_EQ(result.num_odometry_edges, 79);
  EXPECT_EQ(result.num_loop_edges, 10);
  EXPECT_LT(result.final_sum_of_squares, result.initial_sum_of_squares);
  EXPECT_LT(ate_after, kAteReductionFactor * ate_before);
}

TEST(PoseGraphOptimization, RescalesHostedPointsWithTheirFrame) {
  Scene scene = MakeTwoLapScene(SceneOptions(), 11);
  const Map before = scene.map;
  const PgoResult result = RunPoseGraphOptimization(PgoOptions(), &scene.map);
  ASSERT_TRUE(result.ran) << result.skipped_reason;
  ASSERT_EQ(result.scale_per_frame.size(), scene.map.frames.size());

  Sim3 groundtruth_from_estimate;
  Ate(scene.map, scene.groundtruth, &groundtruth_from_estimate);
  double max_scale_change = 0.0;
  for (size_t p = 0; p < scene.map.points.size(); ++p) {
    const Point& point = scene.map.points[p];
    const int64_t host = scene.map.FrameIndex(point.host);
    const double scale = result.scale_per_frame[host];
    max_scale_change = std::max(max_scale_change, std::abs(scale - 1.0));
    // d <- d / s_i'.
    EXPECT_NEAR(point.inv_dist_host * scale, before.points[p].inv_dist_host,
                kIdentityRelTol * before.points[p].inv_dist_host);
    // The point's distance to its host camera, in metres of the aligned
    // corrected map, matches the true one: local geometry follows the
    // corrected frame.
    const Vec3 center =
        scene.map.frames[host].cam_from_world.Inverse().translation;
    const double distance = groundtruth_from_estimate.scale *
                            (PointWorld(scene.map, point) - center).norm();
    const Vec3 center_true =
        scene.groundtruth[(point.host - 100) / 3].world_from_cam.translation;
    const double distance_true =
        (scene.point_world_true[p] - center_true).norm();
    EXPECT_NEAR(distance, distance_true, kPointDistanceRelTol * distance_true)
        << "point " << point.id;
  }
  // The scene's scale drift is actually corrected.
  EXPECT_GT(max_scale_change, 0.1);
}

TEST(PoseGraphOptimization, KeepsFirstFrameFixed) {
  Scene scene = MakeTwoLapScene(SceneOptions(), 13);
  const int64_t first = scene.map.FrameIndex(IdOfStep(0));
  const SE3 cam_from_world = scene.map.frames[first].cam_from_world;
  const PgoResult result = RunPoseGraphOptimization(PgoOptions(), &scene.map);
  ASSERT_TRUE(result.ran) << result.skipped_reason;
  EXPECT_LE(
      PoseDistance(scene.map.frames[first].cam_from_world, cam_from_world),
      kIdentityRelTol);
  EXPECT_NEAR(result.scale_per_frame[first], 1.0, kIdentityRelTol);
}

TEST(PoseGraphOptimization, LeavesExactTrajectoryUnchanged) {
  SceneOptions options;
  options.rotation_drift.setZero();
  options.rotation_noise = 0.0;
  options.translation_noise = 0.0;
  options.scale_drift = 0.0;
  Scene scene = MakeTwoLapScene(options, 17);
  const Map before = scene.map;
  const PgoResult result = RunPoseGraphOptimization(PgoOptions(), &scene.map);
  ASSERT_TRUE(result.ran) << result.skipped_reason;
  ExpectMapsEqual(before, scene.map, kUnchangedTol);
}

TEST(PoseGraphOptimization, SkipsWhenDisabled) {
  Scene scene = MakeTwoLapScene(SceneOptions(), 19);
  const Map before = scene.map;
  PgoOptions options;
  options.enabled = false;
  const PgoResult result = RunPoseGraphOptimization(options, &scene.map);
  EXPECT_FALSE(result.ran);
  EXPECT_NE(result.skipped_reason.find("disabled"), std::string::npos);
  EXPECT_TRUE(result.scale_per_frame.empty());
  ExpectMapsEqual(before, scene.map, 0.0);
}

TEST(PoseGraphOptimization, SkipsWithoutMeasuredLoops) {
  Scene scene = MakeTwoLapScene(SceneOptions(), 23);
  for (LoopEdge& loop : scene.map.loops) loop.a_from_b.reset();
  const Map before = scene.map;
  const PgoResult result = RunPoseGraphOptimization(PgoOptions(), &scene.map);
  EXPECT_FALSE(result.ran);
  EXPECT_NE(result.skipped_reason.find("no loop edge"), std::string::npos);
  ExpectMapsEqual(before, scene.map, 0.0);
}

TEST(PoseGraphOptimization, RejectsLoopWithUnknownFrame) {
  Scene scene = MakeTwoLapScene(SceneOptions(), 29);
  scene.map.loops.push_back({IdOfStep(0), 99999, Sim3()});
  const Map before = scene.map;
  EXPECT_THROW(RunPoseGraphOptimization(PgoOptions(), &scene.map),
               std::invalid_argument);
  ExpectMapsEqual(before, scene.map, 0.0);
}

TEST(PgoOptions, CheckRejectsNonPositiveValues) {
  std::string why;
  EXPECT_TRUE(PgoOptions().Check(&why)) << why;

  PgoOptions options;
  options.loop_scale_weight = 0.0;
  EXPECT_TRUE(CheckRejects(options, "loop_scale_weight", 0.0));
  Map map;
  EXPECT_THROW(RunPoseGraphOptimization(options, &map), std::invalid_argument);

  options = PgoOptions();
  options.max_iterations = 0;
  EXPECT_TRUE(CheckRejects(options, "max_iterations", 0));
}

}  // namespace
}  // namespace dpba
