#include "common/photometric/map_problem.h"

#include <algorithm>
#include <stdexcept>
#include <string>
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

PhotometricProblemData MakeMapProblemData(const Map& map) {
  PhotometricProblemData data;
  data.camera = map.camera;
  data.frames.reserve(map.frames.size());
  for (const Frame& frame : map.frames) {
    data.frames.push_back(ToFrameParameters(frame));
  }
  ProblemStructure structure = MakeProblemStructure(ObservationGraph(map));
  data.point_hosts = std::move(structure.point_hosts);
  data.observations = std::move(structure.observations);
  data.inv_dist.reserve(map.points.size());
  data.host_pixels.reserve(map.points.size());
  for (const Point& point : map.points) {
    data.inv_dist.push_back(point.inv_dist_host);
    data.host_pixels.push_back(point.uv_host);
  }
  return data;
}

std::vector<HostPatch> MakeHostPatches(
    const Camera& camera, const std::vector<const Image*>& images,
    const std::vector<int64_t>& point_hosts,
    const std::vector<Eigen::Vector2d>& host_pixels) {
  if (host_pixels.size() != point_hosts.size()) {
    throw std::invalid_argument(
        "MakeHostPatches: " + std::to_string(host_pixels.size()) +
        " host pixels for " + std::to_string(point_hosts.size()) + " points");
  }
  std::vector<HostPatch> patches(point_hosts.size());
  for (size_t q = 0; q < point_hosts.size(); ++q) {
    const int64_t host = point_hosts[q];
    if (host < 0 || host >= static_cast<int64_t>(images.size()) ||
        images[host] == nullptr) {
      throw std::invalid_argument("MakeHostPatches: no image for host frame " +
                                  std::to_string(host));
    }
    patches[q] = MakeHostPatch(camera, *images[host], host_pixels[q]);
  }
  return patches;
}

void MakeHostPatches(const std::vector<const Image*>& images,
                     PhotometricProblemData* data) {
  if (images.size() != data->frames.size()) {
    throw std::invalid_argument(
        "MakeHostPatches: " + std::to_string(images.size()) + " images for " +
        std::to_string(data->frames.size()) + " frames");
  }
  data->patches = MakeHostPatches(data->camera, images, data->point_hosts,
                                  data->host_pixels);
}

PhotometricProblemData MakeCentralProblemData(
    const Map& map, const std::vector<Image>& images) {
  if (images.size() != map.frames.size()) {
    throw std::invalid_argument(
        "MakeCentralProblemData: " + std::to_string(images.size()) +
        " images for " + std::to_string(map.frames.size()) + " frames");
  }
  PhotometricProblemData data = MakeMapProblemData(map);
  MakeHostPatches(ImagePointers(images), &data);
  return data;
}

}  // namespace dpba
