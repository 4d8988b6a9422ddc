// The map's observations with their ids resolved to positions, and the
// observation graph of suppl. eq. (15)-(16): frames i and j are joined when
// one hosts a point observed in the other. Built once from a map, and used by
// the map statistics, the augmentation, the clustering and the problem
// structure alike.
#pragma once

#include <cstdint>
#include <vector>

#include "common/map/map.h"

namespace dpba {

// An edge {i, j} of the observation graph, seen from i.
struct ObservationGraphEdge {
  int64_t neighbor = 0;       // frame position j
  int64_t num_residuals = 0;  // observations with host i, target j or back
};

// A map observation by position: map.points[point] seen in
// map.frames[target].
struct ResolvedObservation {
  int64_t point = 0;
  int64_t target = 0;
};

class ObservationGraph {
 public:
  // Throws std::invalid_argument naming the point or observation whose id
  // names an unknown frame or point.
  explicit ObservationGraph(const Map& map);

  int64_t num_frames() const { return static_cast<int64_t>(edges_.size()); }
  int64_t num_points() const { return static_cast<int64_t>(hosts_.size()); }

  // The map.frames position of the host of map.points[point].
  int64_t host(int64_t point) const { return hosts_[point]; }
  const std::vector<int64_t>& point_hosts() const { return hosts_; }
  // Per map.observations position, in map order.
  const std::vector<ResolvedObservation>& observations() const {
    return observations_;
  }
  // The targets of a point, in map order: [begin, end).
  const int64_t* targets_begin(int64_t point) const {
    return targets_.data() + target_offsets_[point];
  }
  const int64_t* targets_end(int64_t point) const {
    return targets_.data() + target_offsets_[point + 1];
  }
  bool HasObservation(int64_t point, int64_t target) const;

  // The edges at frame i, sorted by neighbour.
  const std::vector<ObservationGraphEdge>& edges(int64_t frame) const {
    return edges_[frame];
  }
  int64_t num_edges() const { return num_edges_; }
  // The observations between frames i and j, both ways (0: no edge).
  int64_t SharedResiduals(int64_t i, int64_t j) const;
  bool Adjacent(int64_t i, int64_t j) const {
    return SharedResiduals(i, j) > 0;
  }

  // Connected-component label of every frame, labels 0, 1, ... in order of
  // their smallest frame; `num_components` receives their number.
  std::vector<int64_t> ComponentLabels(int64_t* num_components) const;

 private:
  std::vector<int64_t> hosts_;
  std::vector<ResolvedObservation> observations_;
  std::vector<int64_t> target_offsets_;  // CSR over points
  std::vector<int64_t> targets_;
  std::vector<std::vector<ObservationGraphEdge>> edges_;
  int64_t num_edges_ = 0;
};

}  // namespace dpba
