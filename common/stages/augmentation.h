// Map augmentation (paper sec. 3.2): new observations of existing landmarks
// across loop-closure edges, so that global PBA can correct drift.
//
// Interpretation of sec. 3.2 implemented here:
// - The observation graph is that of the map as given (before any
//   observation is added): frames i and j are joined when a point hosted in
//   one is observed in the other.
// - "For each keyframe we consider the set of all keyframes connected via
//   loop-closure edges, and their direct neighbors in the observation
//   graph": each loop edge (a, b), with or without a measurement, yields the
//   candidate pairs {a} x ({b} ∪ N(b)) and {b} x ({a} ∪ N(a)), where N(x)
//   are x's direct neighbours in the observation graph. Only new edges are
//   candidates ("a set of new candidate edges"): pairs already joined in the
//   graph and pairs {i, i} are skipped. Pairs are unordered and
//   deduplicated over all loops.
// - For a candidate pair {i, j}, every point hosted in i is reprojected into
//   j and every point hosted in j into i:
//     point_target = target_from_world * world_from_host * point_host,
//     point_host = bearing_host / inv_dist_host,
//   with bearing_host = Unproject(uv_host). Observation (q, target) is added
//   when all of these hold:
//   - Project succeeds and the projected centre pixel is in bounds, i.e.
//     Camera::IsInImage(uv, margin_px): margin <= u <= width-1-margin and
//     likewise for v. Only the centre is tested. The default margin of
//     10 px (Table 4) covers the +-2 px of DSO's residual pattern.
//   - The relative scale ||point_host|| / ||point_target|| (distance in the
//     host over distance in the target; equal to the ratio of the inverse
//     distances in target and host) lies strictly inside
//     (min_relative_scale, max_relative_scale), (0.7, 1.3) in Table 4.
//   - The map does not have the observation yet (the target always differs
//     from the host, since i != j).
// Occlusion and outliers are not tested, as in the paper; the robust cost
// of the later optimisation handles them.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "common/map/map.h"

namespace dpba {

struct AugmentationOptions {
  bool enabled = true;              // run augmentation before PBA (sec. 3.2)
  double margin_px = 10.0;          // px from the image border, >= 0 (Table 4)
  double min_relative_scale = 0.7;  // exclusive lower bound, in (0, 1)
  double max_relative_scale = 1.3;  // exclusive upper bound, > 1
  int num_threads = 1;              // threads over candidate pairs, > 0

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("enabled", &enabled,
      "add observations across loop-closure edges before PBA (sec. 3.2)");
    v("margin_px", &margin_px,
      "px, >= 0, least distance of a reprojection from the image border "
      "(Table 4: 10)");
    v("min_relative_scale", &min_relative_scale,
      "in (0, 1), exclusive lower bound of distance in host over distance in "
      "target (Table 4: 0.7)");
    v("max_relative_scale", &max_relative_scale,
      "> 1, exclusive upper bound of distance in host over distance in "
      "target (Table 4: 1.3)");
    v("num_threads", &num_threads,
      "> 0, threads over candidate pairs (the result does not depend on it)");
  }
  bool Check(std::string* why) const;
};

struct AugmentationResult {
  int64_t num_candidate_pairs = 0;  // unordered frame pairs {i, j}
  int64_t num_observations_before = 0;
  int64_t num_added = 0;
  double added_fraction = 0.0;  // num_added / num_observations_before, or 0
  double seconds = 0.0;         // wall time
};

// The candidate pairs of the interpretation above, as frame ids (first <
// second), sorted. Throws std::invalid_argument when an observation or loop
// names an unknown point or frame.
std::vector<std::pair<FrameId, FrameId>> AugmentationCandidatePairs(
    const Map& map);

// Appends the new observations to map->observations, sorted by point id and
// then target id; frames, points and loops are unchanged. With
// options.enabled false it adds nothing. Throws std::invalid_argument on
// failed options.Check() or on the unknown ids named above.
AugmentationResult AugmentMap(const AugmentationOptions& options, Map* map);

}  // namespace dpba
