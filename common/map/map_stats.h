// Size and connectivity figures of a map, for the run summary and metrics.
#pragma once

#include <cstdint>

#include "common/map/map.h"

namespace dpba {

struct MapStats {
  int64_t num_frames = 0;
  int64_t num_points = 0;
  int64_t num_observations = 0;
  int64_t num_loops = 0;
  int64_t num_measured_loops = 0;  // loops with a Sim(3) measurement
  int64_t num_groundtruth_poses = 0;
  // The observation graph (suppl. eq. 15-16): frames joined when one hosts a
  // point observed in the other.
  int64_t num_graph_edges = 0;
  int64_t num_graph_components = 0;
  int64_t largest_component_frames = 0;
};

// Throws std::invalid_argument on an observation naming an unknown id.
MapStats ComputeMapStats(const Map& map);

}  // namespace dpba
