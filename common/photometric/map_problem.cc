#include "common/photometric/map_problem.h"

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
  // Grouped by host frame, then by point, each point's targets in map order
  // (the order a stable sort of the map's observations by host and point
  // gives), read from the graph's targets per point: no sort and no second
  // copy of the observations.
  std::vector<int64_t> first_point_of_host(structure.num_frames + 1, 0);
  for (int64_t host : structure.point_hosts) ++first_point_of_host[host + 1];
  for (int64_t i = 0; i < structure.num_frames; ++i) {
    first_point_of_host[i + 1] += first_point_of_host[i];
  }
  std::vector<int64_t> points_by_host(structure.point_hosts.size());
  for (size_t q = 0; q < structure.point_hosts.size(); ++q) {
    points_by_host[first_point_of_host[structure.point_hosts[q]]++] =
        static_cast<int64_t>(q);
  }
  structure.observations.reserve(graph.observations().size());
  for (int64_t q : points_by_host) {
    for (const int64_t* target = graph.targets_begin(q);
         target != graph.targets_end(q); ++target) {
      structure.observations.push_back({graph.host(q), q, *target, 1.0});
    }
  }
  return structure;
}

PhotometricProblemData MakeMapProblemData(const Map& map) {
  PhotometricProblemData data = MakeMapProblemVariables(map);
  SetProblemStructure(MakeProblemStructure(ObservationGraph(map)), &data);
  return data;
}

PhotometricProblemData MakeMapProblemVariables(const Map& map) {
  PhotometricProblemData data;
  data.camera = map.camera;
  data.frames.reserve(map.frames.size());
  for (const Frame& frame : map.frames) {
    data.frames.push_back(ToFrameParameters(frame));
  }
  data.inv_dist.reserve(map.points.size());
  data.host_pixels.reserve(map.points.size());
  for (const Point& point : map.points) {
    data.inv_dist.push_back(point.inv_dist_host);
    data.host_pixels.push_back(point.uv_host);
  }
  return data;
}

void SetProblemStructure(ProblemStructure structure,
                         PhotometricProblemData* data) {
  if (structure.num_frames != static_cast<int64_t>(data->frames.size()) ||
      structure.point_hosts.size() != data->inv_dist.size()) {
    throw std::invalid_argument(
        "SetProblemStructure: a structure of " +
        std::to_string(structure.num_frames) + " frames and " +
        std::to_string(structure.point_hosts.size()) +
        " points for a problem of " + std::to_string(data->frames.size()) +
        " and " + std::to_string(data->inv_dist.size()));
  }
  data->point_hosts = std::move(structure.point_hosts);
  data->observations = std::move(structure.observations);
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
