// The whole map as a photometric problem (eq. 1): frames and points in map
// order, observations grouped by host frame, then point, and the conversions
// between a map's frames and the problem's frame blocks.
#pragma once

#include <cstdint>
#include <vector>

#include "common/geometry/image.h"
#include "common/map/map.h"
#include "common/map/observation_graph.h"
#include "common/photometric/frame_manifold.h"
#include "common/photometric/photometric_problem.h"

namespace dpba {

FrameParameters ToFrameParameters(const Frame& frame);
// Writes pose and brightness of `parameters` into `frame` (id etc. kept).
void SetFrameState(const FrameParameters& parameters, Frame* frame);

// What the decomposition reads of a problem: which frame hosts each point and
// the residuals (host, point, target; weights unused).
struct ProblemStructure {
  int64_t num_frames = 0;
  std::vector<int64_t> point_hosts;
  std::vector<PhotometricObservation> observations;
};

// The structure of the whole map in the numbering of MakeCentralProblemData
// (no images needed), with weight 1 per observation.
ProblemStructure MakeProblemStructure(const ObservationGraph& graph);

// The problem data of the whole map with weight 1 and no penalties, with
// the points' host pixels but no host patches (no images needed). Throws
// std::invalid_argument on an observation naming an unknown point or frame.
PhotometricProblemData MakeMapProblemData(const Map& map);
// The same in two steps, for a caller that frees the map's points and
// observations between them (the dpba master, docs/design.md "Master
// memory"): the frames, inverse distances and host pixels of the map, then
// the point hosts and observations of its MakeProblemStructure (throws
// std::invalid_argument when the sizes differ).
PhotometricProblemData MakeMapProblemVariables(const Map& map);
void SetProblemStructure(ProblemStructure structure,
                         PhotometricProblemData* data);

// The host patches of the points hosted in frames point_hosts[q] at pixels
// host_pixels[q] of `camera` (images[k] belongs to frame k; only the hosts
// are read). Throws std::invalid_argument when a host's image is missing or
// the sizes differ.
std::vector<HostPatch> MakeHostPatches(
    const Camera& camera, const std::vector<const Image*>& images,
    const std::vector<int64_t>& point_hosts,
    const std::vector<Eigen::Vector2d>& host_pixels);

// Makes data->patches from data->host_pixels and the host images
// (images[k] belongs to frame k; only the hosts are read). Throws
// std::invalid_argument when a host's image is missing or the sizes differ.
void MakeHostPatches(const std::vector<const Image*>& images,
                     PhotometricProblemData* data);

// MakeMapProblemData with the host patches (images[k] belongs to
// map.frames[k]). Throws std::invalid_argument on an image count mismatch.
PhotometricProblemData MakeCentralProblemData(const Map& map,
                                              const std::vector<Image>& images);

}  // namespace dpba
