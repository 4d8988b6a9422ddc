#include "common/map/observation_graph.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

namespace dpba {

ObservationGraph::ObservationGraph(const Map& map) {
  const int64_t num_frames = static_cast<int64_t>(map.frames.size());
  const int64_t num_points = static_cast<int64_t>(map.points.size());
  hosts_.resize(num_points);
  for (int64_t q = 0; q < num_points; ++q) {
    hosts_[q] = map.FrameIndex(map.points[q].host);
    if (hosts_[q] < 0) {
      throw std::invalid_argument("point " + std::to_string(map.points[q].id) +
                                  " names unknown host " + "frame " +
                                  std::to_string(map.points[q].host));
    }
  }
  observations_.resize(map.observations.size());
  target_offsets_.assign(num_points + 1, 0);
  for (size_t n = 0; n < map.observations.size(); ++n) {
    const Observation& observation = map.observations[n];
    ResolvedObservation& resolved = observations_[n];
    resolved.point = map.PointIndex(observation.point);
    resolved.target = map.FrameIndex(observation.target);
    if (resolved.point < 0 || resolved.target < 0) {
      throw std::invalid_argument(
          "observation " + std::to_string(n) + " (point " +
          std::to_string(observation.point) + ", target " +
          std::to_string(observation.target) + ") names an unknown " +
          (resolved.point < 0 ? "point" : "frame"));
    }
    ++target_offsets_[resolved.point + 1];
  }
  for (int64_t q = 0; q < num_points; ++q) {
    target_offsets_[q + 1] += target_offsets_[q];
  }
  targets_.resize(observations_.size());
  std::vector<int64_t> fill(target_offsets_.begin(), target_offsets_.end() - 1);
  // Residual counts per unordered frame pair, i < j.
  std::vector<std::pair<int64_t, int64_t>> pairs;
  pairs.reserve(observations_.size());
  for (const ResolvedObservation& observation : observations_) {
    targets_[fill[observation.point]++] = observation.target;
    const int64_t host = hosts_[observation.point];
    if (host == observation.target) continue;
    pairs.emplace_back(std::min(host, observation.target),
                       std::max(host, observation.target));
  }
  std::sort(pairs.begin(), pairs.end());
  edges_.resize(num_frames);
  for (size_t k = 0; k < pairs.size();) {
    size_t end = k;
    while (end < pairs.size() && pairs[end] == pairs[k]) ++end;
    const int64_t count = static_cast<int64_t>(end - k);
    edges_[pairs[k].first].push_back({pairs[k].second, count});
    edges_[pairs[k].second].push_back({pairs[k].first, count});
    ++num_edges_;
    k = end;
  }
  // With the pairs sorted, each list receives its neighbours j < i (while
  // the pairs of smaller first frames are visited) before its j > i, both
  // ascending: every list is sorted.
}

bool ObservationGraph::HasObservation(int64_t point, int64_t target) const {
  return std::find(targets_begin(point), targets_end(point), target) !=
         targets_end(point);
}

int64_t ObservationGraph::SharedResiduals(int64_t i, int64_t j) const {
  const std::vector<ObservationGraphEdge>& list = edges_[i];
  const auto edge =
      std::lower_bound(list.begin(), list.end(), j,
                       [](const ObservationGraphEdge& e, int64_t frame) {
                         return e.neighbor < frame;
                       });
  return edge != list.end() && edge->neighbor == j ? edge->num_residuals : 0;
}

std::vector<int64_t> ObservationGraph::ComponentLabels(
    int64_t* num_components) const {
  std::vector<int64_t> label(edges_.size(), -1);
  std::vector<int64_t> stack;
  int64_t next = 0;
  for (int64_t start = 0; start < num_frames(); ++start) {
    if (label[start] >= 0) continue;
    label[start] = next;
    stack.push_back(start);
    while (!stack.empty()) {
      const int64_t frame = stack.back();
      stack.pop_back();
      for (const ObservationGraphEdge& edge : edges_[frame]) {
        if (label[edge.neighbor] < 0) {
          label[edge.neighbor] = next;
          stack.push_back(edge.neighbor);
        }
      }
    }
    ++next;
  }
  *num_components = next;
  return label;
}

}  // namespace dpba
