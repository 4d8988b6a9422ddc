#include "common/map.h"

#include <algorithm>
#include <stdexcept>

namespace dpba {
namespace {

template <class Id>
int64_t Find(const std::unordered_map<Id, int64_t>& index, Id id) {
  const auto it = index.find(id);
  return it == index.end() ? -1 : it->second;
}

}  // namespace

int64_t Map::FrameIndex(FrameId id) const { return Find(frame_index_, id); }

int64_t Map::PointIndex(PointId id) const { return Find(point_index_, id); }

void Map::RebuildIndex() {
  frame_index_.clear();
  point_index_.clear();
  for (size_t i = 0; i < frames.size(); ++i) {
    if (!frame_index_.emplace(frames[i].id, i).second) {
      throw std::invalid_argument("duplicate frame id " +
                                  std::to_string(frames[i].id));
    }
  }
  for (size_t i = 0; i < points.size(); ++i) {
    if (!point_index_.emplace(points[i].id, i).second) {
      throw std::invalid_argument("duplicate point id " +
                                  std::to_string(points[i].id));
    }
  }
}

std::vector<TimedPose> FrameTrajectory(const Map& map) {
  std::vector<TimedPose> trajectory;
  trajectory.reserve(map.frames.size());
  for (const Frame& frame : map.frames) {
    trajectory.push_back({frame.timestamp, frame.cam_from_world.Inverse()});
  }
  std::stable_sort(trajectory.begin(), trajectory.end(),
                   [](const TimedPose& x, const TimedPose& y) {
                     return x.timestamp < y.timestamp;
                   });
  return trajectory;
}

bool PointInWorld(const Map& map, const Point& point, Vec3* point_world) {
  Vec3 bearing_host;
  if (!map.camera.Unproject(point.uv_host, &bearing_host)) return false;
  const Frame& host = map.frames[map.FrameIndex(point.host)];
  *point_world =
      host.cam_from_world.Inverse() * (bearing_host / point.inv_dist_host);
  return true;
}

}  // namespace dpba
