#include "common/stages/augmentation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/check_message.h"

namespace dpba {
namespace {

using FramePair = std::pair<FrameId, FrameId>;
using ObservationKey = std::pair<PointId, FrameId>;
using test_support::CheckRejects;

constexpr int kWidth = 640;
constexpr int kHeight = 480;
constexpr double kFocal = 400.0;
constexpr int kFramesPerLap = 12;
constexpr double kPlaneZ = 5.0;  // world z of the scene plane

Camera TestCamera() {
  return Camera(CameraModel::kPinhole, kWidth, kHeight,
                {kFocal, kFocal, 0.5 * (kWidth - 1), 0.5 * (kHeight - 1)}, {});
}

// A camera at `centre` looking along world +z (x right, y down), turned by
// `yaw` about its y axis.
SE3 CamFromWorld(const Vec3& centre, double yaw = 0.0) {
  const Quat world_from_cam_rotation = ExpSO3(Vec3(0.0, yaw, 0.0));
  const SE3 world_from_cam(world_from_cam_rotation, centre);
  return world_from_cam.Inverse();
}

void AddFrame(FrameId id, const SE3& cam_from_world, Map* map) {
  Frame frame;
  frame.id = id;
  frame.timestamp = static_cast<double>(id);
  frame.cam_from_world = cam_from_world;
  map->frames.push_back(frame);
}

const Frame& FrameById(const Map& map, FrameId id) {
  return map.frames[map.FrameIndex(id)];
}

// Adds a point hosted in `host` at the world position `point_world`, which
// must project into the host image. Returns its id.
PointId AddPointAt(FrameId host, const Vec3& point_world, Map* map) {
  const Vec3 point_host = FrameById(*map, host).cam_from_world * point_world;
  Vec2 uv_host;
  EXPECT_TRUE(map->camera.Project(point_host, &uv_host));
  EXPECT_TRUE(map->camera.IsInImage(uv_host, 0.0)) << uv_host.transpose();
  Point point;
  point.id = static_cast<PointId>(map->points.size());
  point.host = host;
  point.uv_host = uv_host;
  point.inv_dist_host = 1.0 / point_host.norm();
  map->points.push_back(point);
  return point.id;
}

// The world point seen by frame `frame` at pixel `uv` and distance `dist`.
Vec3 WorldPointSeenAt(const Map& map, FrameId frame, const Vec2& uv,
                      double dist) {
  Vec3 bearing;
  EXPECT_TRUE(map.camera.Unproject(uv, &bearing));
  return FrameById(map, frame).cam_from_world.Inverse() * (dist * bearing);
}

// Two laps along world x; lap 2 (ids kFramesPerLap..) runs near lap 1, a
// little offset, turned and closer to the plane z = kPlaneZ. Every frame
// hosts points on the plane at jittered grid pixels. Observations exist only
// in a sliding window (the next two frames of the same lap) plus a few
// across the first loop, which augmentation must not duplicate. Loops join
// frames k and kFramesPerLap + k.
Map TwoLapScene() {
  Map map;
  map.camera = TestCamera();
  for (int lap = 0; lap < 2; ++lap) {
    for (int k = 0; k < kFramesPerLap; ++k) {
      const Vec3 centre =
          lap == 0 ? Vec3(0.2 * k, 0.0, 0.0) : Vec3(0.2 * k + 0.03, 0.02, 0.4);
      AddFrame(lap * kFramesPerLap + k,
               CamFromWorld(centre, lap == 0 ? 0.0 : 0.03), &map);
    }
  }
  map.RebuildIndex();

  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-8.0, 8.0);
  for (const Frame& frame : map.frames) {
    for (int row = 0; row < 8; ++row) {
      for (int col = 0; col < 10; ++col) {
        const Vec2 uv(20.0 + 66.0 * col + jitter(rng),
                      20.0 + 62.0 * row + jitter(rng));
        Vec3 bearing;
        EXPECT_TRUE(map.camera.Unproject(uv, &bearing));
        const SE3 world_from_cam = frame.cam_from_world.Inverse();
        const Vec3 ray_world = world_from_cam.rotation * bearing;
        const double dist =
            (kPlaneZ - world_from_cam.translation.z()) / ray_world.z();
        AddPointAt(frame.id, world_from_cam * (dist * bearing), &map);
      }
    }
  }
  for (const Point& point : map.points) {
    const FrameId lap_end =
        point.host < kFramesPerLap ? kFramesPerLap : 2 * kFramesPerLap;
    for (FrameId target = point.host + 1;
         target <= point.host + 2 && target < lap_end; ++target) {
      map.observations.push_back({point.id, target});
    }
  }
  for (const Point& point : map.points) {
    if (point.host == 3 && point.id % 4 == 0) {
      map.observations.push_back({point.id, kFramesPerLap + 3});
    }
  }
  for (FrameId k : {3, 8}) map.loops.push_back({k, kFramesPerLap + k, {}});
  map.RebuildIndex();
  return map;
}

// Candidate pairs recomputed from the definition with ordered containers.
std::set<FramePair> BruteForceCandidatePairs(const Map& map) {
  std::map<PointId, FrameId> host_of;
  for (const Point& point : map.points) host_of[point.id] = point.host;
  std::map<FrameId, std::set<FrameId>> neighbours;
  for (const Observation& observation : map.observations) {
    const FrameId host = host_of.at(observation.point);
    neighbours[host].insert(observation.target);
    neighbours[observation.target].insert(host);
  }
  std::set<FramePair> pairs;
  for (const LoopEdge& loop : map.loops) {
    for (const auto& [keyframe, partner] :
         {std::pair(loop.a, loop.b), std::pair(loop.b, loop.a)}) {
      std::set<FrameId> side = neighbours[partner];
      side.insert(partner);
      for (FrameId j : side) {
        if (j != keyframe && !neighbours[keyframe].count(j)) {
          pairs.emplace(std::min(keyframe, j), std::max(keyframe, j));
        }
      }
    }
  }
  return pairs;
}

// The observations the rule of sec. 3.2 adds for the given frame pairs,
// recomputed point by point through world coordinates.
std::set<ObservationKey> BruteForceAdded(const Map& map,
                                         const std::set<FramePair>& pairs,
                                         const AugmentationOptions& options) {
  std::set<ObservationKey> existing;
  for (const Observation& observation : map.observations) {
    existing.emplace(observation.point, observation.target);
  }
  std::set<ObservationKey> added;
  for (const Point& point : map.points) {
    Vec3 bearing_host;
    if (!map.camera.Unproject(point.uv_host, &bearing_host)) continue;
    const Vec3 point_world =
        FrameById(map, point.host).cam_from_world.Inverse() *
        (bearing_host / point.inv_dist_host);
    for (const Frame& target : map.frames) {
      const FramePair pair(std::min(point.host, target.id),
                           std::max(point.host, target.id));
      if (target.id == point.host || pairs.count(pair) == 0) continue;
      const Vec3 point_target = target.cam_from_world * point_world;
      const double relative_scale =
          (1.0 / point.inv_dist_host) / point_target.norm();
      Vec2 uv;
      if (relative_scale > options.min_relative_scale &&
          relative_scale < options.max_relative_scale &&
          map.camera.Project(point_target, &uv) &&
          map.camera.IsInImage(uv, options.margin_px) &&
          existing.count({point.id, target.id}) == 0) {
        added.emplace(point.id, target.id);
      }
    }
  }
  return added;
}

std::set<FramePair> AllFramePairs(const Map& map) {
  std::set<FramePair> pairs;
  for (const Frame& i : map.frames) {
    for (const Frame& j : map.frames) {
      if (i.id < j.id) pairs.emplace(i.id, j.id);
    }
  }
  return pairs;
}

std::vector<ObservationKey> AddedObservations(const Map& map,
                                              size_t num_before) {
  std::vector<ObservationKey> added;
  for (size_t k = num_before; k < map.observations.size(); ++k) {
    added.emplace_back(map.observations[k].point, map.observations[k].target);
  }
  return added;
}

TEST(AugmentationOptions, DefaultsAreTable4) {
  const AugmentationOptions options;
  EXPECT_TRUE(options.enabled);
  EXPECT_EQ(options.num_threads, 1);
  EXPECT_EQ(options.margin_px, 10.0);
  EXPECT_EQ(options.min_relative_scale, 0.7);
  EXPECT_EQ(options.max_relative_scale, 1.3);
  std::string why;
  EXPECT_TRUE(options.Check(&why)) << why;
}

TEST(AugmentationOptions, CheckRejectsBadValues) {
  AugmentationOptions options;
  options.margin_px = -1.0;
  EXPECT_TRUE(CheckRejects(options, "margin_px", -1.0));
  options = AugmentationOptions();
  options.min_relative_scale = 1.0;
  EXPECT_TRUE(CheckRejects(options, "min_relative_scale", 1.0));
  options = AugmentationOptions();
  options.min_relative_scale = 0.0;
  EXPECT_TRUE(CheckRejects(options, "min_relative_scale", 0.0));
  options = AugmentationOptions();
  options.max_relative_scale = 0.9;
  EXPECT_TRUE(CheckRejects(options, "max_relative_scale", 0.9));
  options = AugmentationOptions();
  options.num_threads = 0;
  EXPECT_TRUE(CheckRejects(options, "num_threads", 0));

  Map map = TwoLapScene();
  EXPECT_THROW(AugmentMap(options, &map), std::invalid_argument);
}

TEST(AugmentMap, CandidatePairsFollowLoopsAndTheirNeighbours) {
  const Map map = TwoLapScene();
  const std::set<FramePair> expected = BruteForceCandidatePairs(map);
  const std::vector<FramePair> pairs = AugmentationCandidatePairs(map);
  EXPECT_EQ(std::set<FramePair>(pairs.begin(), pairs.end()), expected);
  EXPECT_EQ(pairs.size(), expected.size());
  EXPECT_TRUE(std::is_sorted(pairs.begin(), pairs.end()));
  // Loop (3, 15): frame 3 neighbours 1..5 and 15, frame 15 neighbours
  // 13..17 and 3; candidates are 3 x {13..17} and 15 x {1..5}, less pairs
  // already joined. Loop (8, 20): 8 x {18..22} and 20 x {6..10}.
  EXPECT_TRUE(expected.count({3, 17}));
  EXPECT_TRUE(expected.count({1, 15}));
  EXPECT_TRUE(expected.count({8, 18}));
  EXPECT_TRUE(expected.count({10, 20}));
  EXPECT_FALSE(expected.count({1, 17}));  // neighbours of both ends
  EXPECT_FALSE(expected.count({10, 18}));
  EXPECT_FALSE(expected.count({3, 5}));   // already joined: not a new edge
  EXPECT_FALSE(expected.count({3, 15}));  // the loop itself is observed
  EXPECT_FALSE(expected.count({0, 20}));
  EXPECT_FALSE(expected.count({6, 17}));
}

TEST(AugmentMap, MatchesBruteForceOverCandidatePairs) {
  Map map = TwoLapScene();
  const Map before = map;
  const AugmentationOptions options;
  const std::set<FramePair> candidates = BruteForceCandidatePairs(before);
  const std::set<ObservationKey> expected =
      BruteForceAdded(before, candidates, options);

  const auto start = std::chrono::steady_clock::now();
  const AugmentationResult result = AugmentMap(options, &map);
  const double outer_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();

  const std::vector<ObservationKey> added =
      AddedObservations(map, before.observations.size());
  EXPECT_EQ(std::set<ObservationKey>(added.begin(), added.end()), expected);
  EXPECT_EQ(result.num_added, static_cast<int64_t>(expected.size()));
  EXPECT_EQ(added.size(), expected.size());
  EXPECT_GT(result.num_added, 0);
  EXPECT_EQ(result.num_candidate_pairs,
            static_cast<int64_t>(candidates.size()));
  EXPECT_EQ(result.num_observations_before,
            static_cast<int64_t>(before.observations.size()));
  EXPECT_DOUBLE_EQ(result.added_fraction,
                   static_cast<double>(result.num_added) /
                       static_cast<double>(before.observations.size()));
  // The stage's own time, in seconds, lies within the call's.
  EXPECT_GT(result.seconds, 0.0);
  EXPECT_LE(result.seconds, outer_seconds);
  EXPECT_TRUE(std::is_sorted(added.begin(), added.end()));
  // The map is unchanged otherwise.
  EXPECT_EQ(map.points.size(), before.points.size());
  EXPECT_EQ(map.frames.size(), before.frames.size());
  for (size_t k = 0; k < before.observations.size(); ++k) {
    EXPECT_EQ(map.observations[k].point, before.observations[k].point);
    EXPECT_EQ(map.observations[k].target, before.observations[k].target);
  }
}

TEST(AugmentMap, AddsOnlyAcrossCandidatePairsWithoutDuplicates) {
  Map map = TwoLapScene();
  const Map before = map;
  const std::set<FramePair> candidates = BruteForceCandidatePairs(before);
  // The restriction matters: the same rules over all frame pairs would add
  // more, e.g. within a lap and across frames far from any loop.
  EXPECT_GT(BruteForceAdded(before, AllFramePairs(before), {}).size(),
            BruteForceAdded(before, candidates, {}).size());

  AugmentMap(AugmentationOptions(), &map);

  std::map<PointId, FrameId> host_of;
  for (const Point& point : map.points) host_of[point.id] = point.host;
  for (const auto& [point, target] :
       AddedObservations(map, before.observations.size())) {
    const FrameId host = host_of.at(point);
    EXPECT_NE(host, target);
    EXPECT_TRUE(
        candidates.count({std::min(host, target), std::max(host, target)}))
        << "point " << point << " host " << host << " target " << target;
  }
  std::set<ObservationKey> all;
  for (const Observation& observation : map.observations) {
    EXPECT_TRUE(all.emplace(observation.point, observation.target).second)
        << "duplicate (" << observation.point << ", " << observation.target
        << ")";
  }
}

TEST(AugmentMap, ResultDoesNotDependOnThreads) {
  Map single = TwoLapScene();
  Map multi = single;
  AugmentMap(AugmentationOptions(), &single);
  AugmentationOptions options;
  options.num_threads = 3;
  AugmentMap(options, &multi);
  ASSERT_EQ(multi.observations.size(), single.observations.size());
  for (size_t k = 0; k < single.observations.size(); ++k) {
    EXPECT_EQ(multi.observations[k].point, single.observations[k].point);
    EXPECT_EQ(multi.observations[k].target, single.observations[k].target);
  }
}

TEST(AugmentMap, AddsInBothDirectionsOfALoop) {
  Map map = TwoLapScene();
  const size_t num_before = map.observations.size();
  AugmentMap(AugmentationOptions(), &map);

  std::map<PointId, FrameId> host_of;
  for (const Point& point : map.points) host_of[point.id] = point.host;
  int lap1_into_lap2 = 0;
  int lap2_into_lap1 = 0;
  for (const auto& [point, target] : AddedObservations(map, num_before)) {
    const bool host_in_lap1 = host_of.at(point) < kFramesPerLap;
    const bool target_in_lap1 = target < kFramesPerLap;
    if (host_in_lap1 && !target_in_lap1) ++lap1_into_lap2;
    if (!host_in_lap1 && target_in_lap1) ++lap2_into_lap1;
  }
  EXPECT_GT(lap1_into_lap2, 0);
  EXPECT_GT(lap2_into_lap1, 0);
}

TEST(AugmentMap, NoLoopsAddsNothing) {
  Map map = TwoLapScene();
  map.loops.clear();
  const size_t num_before = map.observations.size();
  const AugmentationResult result = AugmentMap(AugmentationOptions(), &map);
  EXPECT_EQ(result.num_candidate_pairs, 0);
  EXPECT_EQ(result.num_added, 0);
  EXPECT_EQ(result.added_fraction, 0.0);
  EXPECT_EQ(map.observations.size(), num_before);
}

TEST(AugmentMap, DisabledAddsNothing) {
  Map map = TwoLapScene();
  const size_t num_before = map.observations.size();
  AugmentationOptions options;
  options.enabled = false;
  const AugmentationResult result = AugmentMap(options, &map);
  EXPECT_EQ(result.num_added, 0);
  EXPECT_EQ(result.num_observations_before, static_cast<int64_t>(num_before));
  EXPECT_EQ(map.observations.size(), num_before);
}

// Frames 0 and 1 form a loop without any observation. Points are placed so
// that they reproject into the other frame 9 px or 11 px from each border.
TEST(AugmentMap, ObeysTheBoundaryMargin) {
  Map map;
  map.camera = TestCamera();
  AddFrame(0, CamFromWorld(Vec3(0.0, 0.0, 0.0)), &map);
  AddFrame(1, CamFromWorld(Vec3(0.02, -0.02, 0.0), 0.003), &map);
  map.loops.push_back({0, 1, {}});
  map.RebuildIndex();

  constexpr double kDist = 4.0;  // shifts the other frame's pixel by ~2 px
  const double right = kWidth - 1;
  const double bottom = kHeight - 1;
  const double mid_u = 0.5 * right;
  const double mid_v = 0.5 * bottom;
  std::set<ObservationKey> expected;
  for (const auto& [host, target] : {FramePair(0, 1), FramePair(1, 0)}) {
    for (double border_distance : {9.0, 11.0}) {
      const double d = border_distance;
      for (const Vec2& uv_target : {Vec2(d, mid_v), Vec2(right - d, mid_v),
                                    Vec2(mid_u, d), Vec2(mid_u, bottom - d)}) {
        const PointId id = AddPointAt(
            host, WorldPointSeenAt(map, target, uv_target, kDist), &map);
        if (border_distance > 10.0) expected.emplace(id, target);
      }
    }
  }

  const AugmentationResult result = AugmentMap(AugmentationOptions(), &map);
  const std::vector<ObservationKey> added = AddedObservations(map, 0);
  EXPECT_EQ(std::set<ObservationKey>(added.begin(), added.end()), expected);
  EXPECT_EQ(result.num_added, 8);
  EXPECT_EQ(result.num_candidate_pairs, 1);
}

// Frame 0 hosts a point 4 m ahead; loop partners on its optical axis see it
// at other distances, so the ratio ||X_host|| / ||X_target|| is known.
TEST(AugmentMap, ObeysTheRelativeScale) {
  Map map;
  map.camera = TestCamera();
  constexpr double kDistHost = 4.0;
  AddFrame(0, CamFromWorld(Vec3::Zero()), &map);
  const std::vector<double> ratios = {4.0, 0.57, 1.31, 1.29, 0.69, 0.71};
  for (size_t k = 0; k < ratios.size(); ++k) {
    const double dist_target = kDistHost / ratios[k];
    const FrameId id = static_cast<FrameId>(k + 1);
    AddFrame(id, CamFromWorld(Vec3(0.0, 0.0, kDistHost - dist_target)), &map);
    map.loops.push_back({0, id, {}});
  }
  map.RebuildIndex();
  const PointId point = AddPointAt(0, Vec3(0.0, 0.0, kDistHost), &map);

  AugmentMap(AugmentationOptions(), &map);

  const std::vector<ObservationKey> added = AddedObservations(map, 0);
  const std::vector<ObservationKey> expected = {{point, 4}, {point, 6}};
  EXPECT_EQ(added, expected);
}

TEST(AugmentMap, RejectsLoopToUnknownFrame) {
  Map map = TwoLapScene();
  map.loops.push_back({0, 999, {}});
  EXPECT_THROW(AugmentMap(AugmentationOptions(), &map), std::invalid_argument);
}

}  // namespace
}  // namespace dpba
