#include "common/map_stats.h"

#include <algorithm>
#include <numeric>
#include <set>
#include <utility>
#include <vector>

namespace dpba {
namespace {

int64_t FindRoot(std::vector<int64_t>& parent, int64_t i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

MapStats ComputeMapStats(const Map& map) {
  MapStats stats;
  stats.num_frames = static_cast<int64_t>(map.frames.size());
  stats.num_points = static_cast<int64_t>(map.points.size());
  stats.num_observations = static_cast<int64_t>(map.observations.size());
  stats.num_loops = static_cast<int64_t>(map.loops.size());
  stats.num_measured_loops = std::count_if(
      map.loops.begin(), map.loops.end(),
      [](const LoopEdge& loop) { return loop.a_from_b.has_value(); });
  stats.num_groundtruth_poses = static_cast<int64_t>(map.groundtruth.size());

  std::set<std::pair<int64_t, int64_t>> edges;
  std::vector<int64_t> parent(map.frames.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (const Observation& observation : map.observations) {
    const Point& point = map.points[map.PointIndex(observation.point)];
    const int64_t host = map.FrameIndex(point.host);
    const int64_t target = map.FrameIndex(observation.target);
    edges.emplace(std::min(host, target), std::max(host, target));
    parent[FindRoot(parent, host)] = FindRoot(parent, target);
  }
  stats.num_graph_edges = static_cast<int64_t>(edges.size());
  std::vector<int64_t> component_size(map.frames.size(), 0);
  for (size_t i = 0; i < map.frames.size(); ++i) {
    ++component_size[FindRoot(parent, static_cast<int64_t>(i))];
  }
  for (int64_t size : component_size) {
    if (size > 0) ++stats.num_graph_components;
    stats.largest_component_frames =
        std::max(stats.largest_component_frames, size);
  }
  return stats;
}

}  // namespace dpba
