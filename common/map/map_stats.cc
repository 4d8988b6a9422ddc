#include "common/map/map_stats.h"

#include <algorithm>

#include "common/map/observation_graph.h"

namespace dpba {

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

  const ObservationGraph graph(map);
  stats.num_graph_edges = graph.num_edges();
  const std::vector<int64_t> component =
      graph.ComponentLabels(&stats.num_graph_components);
  std::vector<int64_t> component_size(stats.num_graph_components, 0);
  for (int64_t label : component) ++component_size[label];
  for (int64_t size : component_size) {
    stats.largest_component_frames =
        std::max(stats.largest_component_frames, size);
  }
  return stats;
}

}  // namespace dpba
