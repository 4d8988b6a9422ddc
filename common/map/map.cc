#include "common/map/map.h"

#include <algorithm>
#include <stdexcept>

namespace dpba {
namespace {

// The position of `id` in `items` by `index`, checked against the vector:
// its size must be the indexed one and the entry found must carry the id.
template <class Item, class Id>
int64_t Find(const std::vector<std::pair<Id, int64_t>>& index,
             int64_t indexed_size, const std::vector<Item>& items, Id id,
             const char* what) {
  const auto stale = [&]() {
    return std::logic_error(std::string("the map's ") + what +
                            " index is stale: RebuildIndex() after changing " +
                            "the map's " + what + "s");
  };
  if (indexed_size != static_cast<int64_t>(items.size())) throw stale();
  const auto it = std::lower_bound(index.begin(), index.end(), id,
                                   [](const std::pair<Id, int64_t>& entry,
                                      Id key) { return entry.first < key; });
  if (it == index.end() || it->first != id) return -1;
  if (items[it->second].id != id) throw stale();
  return it->second;
}

// The sorted (id, position) index of `items`; throws std::invalid_argument
// on a duplicate id.
template <class Item>
auto MakeIndex(const std::vector<Item>& items, const char* what) {
  std::vector<std::pair<decltype(Item::id), int64_t>> index(items.size());
  for (size_t i = 0; i < items.size(); ++i) {
    index[i] = {items[i].id, static_cast<int64_t>(i)};
  }
  std::sort(index.begin(), index.end());
  const auto duplicate = std::adjacent_find(
      index.begin(), index.end(),
      [](const auto& x, const auto& y) { return x.first == y.first; });
  if (duplicate != index.end()) {
    throw std::invalid_argument(std::string("duplicate ") + what + " id " +
                                std::to_string(duplicate->first));
  }
  return index;
}

}  // namespace

int64_t Map::FrameIndex(FrameId id) const {
  return Find(frame_index_, indexed_frames_, frames, id, "frame");
}

int64_t Map::PointIndex(PointId id) const {
  return Find(point_index_, indexed_points_, points, id, "point");
}

const Frame& Map::FrameById(FrameId id) const {
  const int64_t index = FrameIndex(id);
  if (index < 0)
    throw std::out_of_range("unknown frame id " + std::to_string(id));
  return frames[index];
}

const Point& Map::PointById(PointId id) const {
  const int64_t index = PointIndex(id);
  if (index < 0)
    throw std::out_of_range("unknown point id " + std::to_string(id));
  return points[index];
}

void Map::RebuildIndex() {
  indexed_frames_ = indexed_points_ = -1;
  frame_index_ = MakeIndex(frames, "frame");
  point_index_ = MakeIndex(points, "point");
  indexed_frames_ = static_cast<int64_t>(frames.size());
  indexed_points_ = static_cast<int64_t>(points.size());
}

bool WasApplied(const Map& map, const std::string& stage) {
  return std::find(map.applied_stages.begin(), map.applied_stages.end(),
                   stage) != map.applied_stages.end();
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
  *point_world = map.FrameById(point.host).cam_from_world.Inverse() *
                 (bearing_host / point.inv_dist_host);
  return true;
}

}  // namespace dpba
