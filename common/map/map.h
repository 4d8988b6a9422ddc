// The in-memory map: keyframes, landmarks, observations, loop edges and
// optional ground truth (docs/map_format.md). Poses are stored as the
// paper's world-to-camera T_i (`cam_from_world`); files hold camera-to-world.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/geometry/camera.h"
#include "common/geometry/geometry.h"

namespace dpba {

using FrameId = int64_t;
using PointId = int64_t;

struct Frame {
  FrameId id = 0;
  double timestamp = 0.0;  // seconds
  std::string image;       // path relative to the map directory
  SE3 cam_from_world;      // the paper's T_i
  double a = 0.0;          // affine brightness, eq. (2)
  double b = 0.0;
};

struct Point {
  PointId id = 0;
  FrameId host = 0;
  Vec2 uv_host = Vec2::Zero();  // pixel in the host image
  double inv_dist_host = 0.0;   // 1/||X|| from the host centre, d_q of eq. (3)
};

struct Observation {
  PointId point = 0;
  FrameId target = 0;
};

struct LoopEdge {
  FrameId a = 0;
  FrameId b = 0;
  // The pose of b in the frame of a (T_a_b, with scale), when measured.
  std::optional<Sim3> a_from_b;
};

struct TimedPose {
  double timestamp = 0.0;
  SE3 world_from_cam;
};

struct Map {
  Camera camera;
  std::string directory;  // where `Frame::image` paths are relative to
  std::vector<Frame> frames;
  std::vector<Point> points;
  std::vector<Observation> observations;
  std::vector<LoopEdge> loops;
  std::vector<TimedPose> groundtruth;  // empty when the map has none
  // The pipeline stages already applied to this map, in order
  // (provenance.yaml; MapStageNames()). Empty for a map as a front end made it.
  std::vector<std::string> applied_stages;

  // Position of an id in `frames` / `points`, or -1 for an unknown id.
  // The index is made by RebuildIndex(); a lookup in an index that no longer
  // matches the vectors (frames or points added or removed, or reordered
  // since) throws std::logic_error instead of answering from stale data.
  int64_t FrameIndex(FrameId id) const;
  int64_t PointIndex(PointId id) const;
  // The frame / point of an id; throws std::out_of_range naming the id when
  // it is unknown, std::logic_error when the index is stale.
  const Frame& FrameById(FrameId id) const;
  const Point& PointById(PointId id) const;
  // Throws std::invalid_argument on a duplicate id.
  void RebuildIndex();

 private:
  // (id, position) sorted by id: 16 bytes an entry, a third of a hash map.
  std::vector<std::pair<FrameId, int64_t>> frame_index_;
  std::vector<std::pair<PointId, int64_t>> point_index_;
  // Sizes of `frames` / `points` when the index was made; -1: never made.
  int64_t indexed_frames_ = -1;
  int64_t indexed_points_ = -1;
};

// The stage names provenance.yaml may list.
inline const std::vector<std::string>& MapStageNames() {
  static const std::vector<std::string> names = {"pgo", "augment", "pba",
                                                 "dpba"};
  return names;
}
bool WasApplied(const Map& map, const std::string& stage);

// Camera-to-world poses of all frames, sorted by timestamp (for TUM output).
std::vector<TimedPose> FrameTrajectory(const Map& map);

// A landmark's position in world coordinates: the host's world_from_cam
// applied to bearing / inv_dist; false when the host pixel cannot be
// unprojected.
bool PointInWorld(const Map& map, const Point& point, Vec3* point_world);

}  // namespace dpba
