#include "common/photometric/map_problem.h"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace dpba {

FrameParameters ToFrameParameters(const Frame& frame) {
  return ToFrameParameters(frame.cam_from_world, frame.a, frame.b);
}

void SetFrameState(const FrameParameters& parameters, Frame* frame) {
  frame->cam_from_world = CamFromWorld(parameters);
  frame->a = parameters[7];
  frame->b = parameters[8];
}

ProblemStructure MakeProblemStructure(const ObservationGraph& graph) {
  ProblemStructure structure;
  structure.num_frames = graph.num_frames();
  structure.point_hosts = graph.point_hosts();
  structure.observations.reserve(graph.observations().size());
  for (const ResolvedObservation& observation : graph.observations()) {
    structure.observations.push_back({graph.host(observation.point),
                                      observation.point, observation.target,
                                      1.0});
  }
  std::stable_sort(
      structure.observations.begin(), structure.observations.end(),
      [](const PhotometricObservation& x, const PhotometricObservation& y) {
        return x.host != y.host ? x.host < y.host : x.point < y.point;
      });
  return structure;
}

PhotometricProblemData MakeCentralProblemData(
    const Map& map, const std::vector<Image>& images) {
  if (images.size() != map.frames.size()) {
    throw std::invalid_argument(
        "MakeCentralProblemData: need one image per "
        "frame");
  }
  PhotometricProblemData data;
  data.camera = map.camera;
  data.frames.reserve(map.frames.size());
  for (const Frame& frame : map.frames) {
    data.frames.push_back(ToFrameParameters(frame));
  }
  ProblemStructure structure = MakeProblemStructure(ObservationGraph(map));
  data.point_hosts = std::move(structure.point_hosts);
  data.observations = std::move(structure.observations);
  const size_t num_points = map.points.size();
  data.patches.resize(num_points);
  data.inv_dist.resize(num_points);
  for (size_t q = 0; q < num_points; ++q) {
    const Point& point = map.points[q];
    data.patches[q] =
        MakeHostPatch(map.camera, images[data.point_hosts[q]], point.uv_host);
    data.inv_dist[q] = point.inv_dist_host;
  }
  return data;
}

}  // namespace dpba
