// Loop-closure edges measured as LDSO measures them (Gao et al., IROS
// 2018): keyframe pairs that the initial poses place at the same spot but
// far apart in time, ORB matches between their left images, and the pose
// from PnP with RANSAC on the 3D points (stereo or depth image) of the
// first keyframe. An edge is written as loops.csv defines it
// (docs/map_format.md): b's pose in a's coordinates, scale 1 (the depth is
// metric).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "common/geometry/camera.h"
#include "common/geometry/geometry.h"
#include "common/geometry/image.h"
#include "common/map/map.h"
#include "common/map/observation_graph.h"
#include "import/keyframe_depth.h"
#include "import/loop_alignment.h"

namespace dpba {
namespace importer {

// Which keyframe pairs may close a loop, from the initial poses and the
// observations: pairs far apart in index with near centres and optical axes,
// less the pairs the observations already join, at most a few per keyframe.
struct LoopCandidateOptions {
  int min_index_gap = 10;            // difference of the indices, >= 1
  double max_distance = 1.0;         // m between the camera centres, > 0
  double max_axis_angle_deg = 30.0;  // deg between optical axes, (0, 180]
  // Observations of points hosted in one keyframe of a pair in the other,
  // both ways, that a pair may share and still be measured (more: the
  // observations join the pair already); -1: no limit. On EuRoC V1_01 the
  // count does not tell accepted loops from rejected ones: its candidates
  // share 32 to 185 observations, the accepted ones up to 164 (up to 228
  // both with no bound on the targets per point), so 250 skips none of
  // them. On TUM fr1_rpy it skips 17 of 2411 candidates (108 keyframes).
  int64_t max_shared_observations = 250;
  // Candidates a keyframe takes part in at most, the nearest first, after
  // the co-visible pairs are skipped; 0: no limit. The bound keeps the
  // pairs to measure linear in the keyframes (at most 4 per keyframe) where
  // the camera stays in one spot: on TUM fr1_rpy, 355 of 2411 candidates
  // (108 keyframes, 20 s), 640 of 6402 with every image a keyframe. On
  // EuRoC V1_01 about a quarter of the candidates become loops: of its 24
  // accepted loops, the nearest 3, 5 and 7 per keyframe keep 16, 20 and 23
  // at ground-truth poses (14, 20, 23 with the pipeline test's drift), 8
  // keep all (98 of 105 candidates measured, 102 of 112 with the drift).
  int max_per_keyframe = 8;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("min_index_gap", &min_index_gap,
      "keyframes, smallest difference of the two keyframe indices, >= 1");
    v("max_distance", &max_distance,
      "m, largest distance of the two camera centres, > 0");
    v("max_axis_angle_deg", &max_axis_angle_deg,
      "deg, largest angle of the two optical axes, in (0, 180]");
    v("max_shared_observations", &max_shared_observations,
      "observations between the two keyframes (points hosted in either, "
      "observed in the other) above which a pair is skipped as already "
      "joined, >= 0, -1: no limit");
    v("max_per_keyframe", &max_per_keyframe,
      "candidates a keyframe takes part in at most (the nearest first, "
      "after the skipped pairs), >= 0, 0: no limit");
  }
  bool Check(std::string* why) const;
};

// The ORB matching and the PnP that measure a candidate.
struct LoopMeasurementOptions {
  int num_features = 1000;  // ORB features per image, >= 1
  double ratio = 0.8;       // Lowe's ratio test, in (0, 1]
  // px, RANSAC's reprojection bound, > 0. On EuRoC V1_01 at ground-truth
  // poses, 4 px let a loop 45 deg off pass and 1 px kept 5 of 105
  // candidates; 2 px kept 27, none more than 6 deg off.
  double ransac_threshold_px = 2.0;
  int ransac_iterations = 200;       // >= 1
  double ransac_confidence = 0.999;  // in (0, 1)
  int min_inliers = 30;              // PnP inliers of an accepted edge, >= 4
  double min_inlier_ratio = 0.3;     // inliers / matches, in [0, 1]

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("num_features", &num_features, "ORB features per image, >= 1");
    v("ratio", &ratio,
      "Lowe's ratio test: best over second-best Hamming distance at most "
      "this, in (0, 1]");
    v("ransac_threshold_px", &ransac_threshold_px,
      "px, largest reprojection error of a PnP inlier, > 0");
    v("ransac_iterations", &ransac_iterations, "PnP RANSAC iterations, >= 1");
    v("ransac_confidence", &ransac_confidence,
      "PnP RANSAC confidence, in (0, 1)");
    v("min_inliers", &min_inliers,
      "PnP inliers an edge needs (also the matches it needs), >= 4");
    v("min_inlier_ratio", &min_inlier_ratio,
      "PnP inliers over matches an edge needs, in [0, 1]");
  }
  bool Check(std::string* why) const;
};

struct LoopClosureOptions {
  bool enabled = true;  // measure loops and write them with the map
  LoopCandidateOptions candidates;
  LoopMeasurementOptions measurement;
  LoopAlignmentOptions alignment;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("enabled", &enabled, "measure loop closures and write loops.csv");
    v("candidates", &candidates, "keyframe pairs that may close a loop");
    v("measurement", &measurement, "ORB matching and PnP of a candidate");
    v("alignment", &alignment, "photometric refinement of an edge's PnP pose");
  }
  bool Check(std::string* why) const;
};

// The ORB features of one keyframe's left image: every keypoint's
// normalised coordinates (x/z, y/z of its bearing, the camera's exact
// unprojection) and, where the keyframe's depth gives one, its 3D point in
// camera coordinates.
struct LoopFeatures {
  std::vector<Vec2> normalised;             // per keypoint
  std::vector<std::optional<Vec3>> points;  // per keypoint, cam coordinates
  cv::Mat descriptors;                      // one ORB row per keypoint
};

// `depth` is the depth of `left_image`, whose camera is `camera`.
LoopFeatures ExtractLoopFeatures(const cv::Mat& left_image,
                                 const KeyframeDepth& depth,
                                 const Camera& camera,
                                 const LoopMeasurementOptions& options);

struct PnpResult {
  std::optional<SE3> j_from_i;  // nullopt when the PnP failed
  int num_inliers = 0;
};

// The pose of camera j from 3D points in camera i and their normalised
// coordinates in j (solvePnPRansac with an identity camera matrix, then a
// Levenberg-Marquardt refinement on the inliers); num_inliers counts the
// correspondences the refined pose puts in front of j within the
// threshold. `focal` (px) converts ransac_threshold_px into normalised
// units.
PnpResult SolveLoopPnp(const std::vector<Vec3>& points_i,
                       const std::vector<Vec2>& normalised_j, double focal,
                       const LoopMeasurementOptions& options);

enum class LoopOutcome {
  kAccepted,
  kTooFewMatches,
  kPnpFailed,
  kTooFewInliers,
  kAlignmentRejected
};

struct LoopMeasurement {
  LoopOutcome outcome = LoopOutcome::kTooFewMatches;
  int num_matches = 0;
  int num_inliers = 0;
  SE3 j_from_i;  // when accepted
};

// Matches the features of i that have a 3D point against all of j's and
// solves the PnP; accepted with enough inliers, absolute and relative
// (too few of either counts as kTooFewInliers).
LoopMeasurement MeasureLoop(const LoopFeatures& i, const LoopFeatures& j,
                            double focal,
                            const LoopMeasurementOptions& options);

// The candidates of FindLoopCandidates and what became of them:
// num_candidates = num_covisible + num_over_per_keyframe + num_measured,
// num_measured = num_accepted + num_rejected().
struct LoopReport {
  int num_candidates = 0;  // pairs within the index gap, distance and angle
  int num_covisible = 0;   // skipped: more than max_shared_observations
  int num_over_per_keyframe = 0;  // dropped by max_per_keyframe
  int num_measured = 0;
  int num_accepted = 0;
  int num_too_few_matches = 0;
  int num_pnp_failed = 0;
  int num_too_few_inliers = 0;
  int num_alignment_rejected = 0;
  int num_rejected() const {
    return num_too_few_matches + num_pnp_failed + num_too_few_inliers +
           num_alignment_rejected;
  }
};

// Index pairs (i < j) of the keyframes to measure, each pair once, in
// order: of the pairs that the poses (camera-to-world, in keyframe order)
// make candidates, those sharing at most max_shared_observations in
// `observations` (its frames in the same order), then at most
// max_per_keyframe per keyframe, the nearest first. Counts the candidates
// into `report` (its candidate fields) when given; throws
// std::invalid_argument when the graph's frames are not the poses'.
std::vector<std::pair<size_t, size_t>> FindLoopCandidates(
    const std::vector<SE3>& world_from_cam,
    const ObservationGraph& observations, const LoopCandidateOptions& options,
    LoopReport* report = nullptr);

// Measures the candidates (FindLoopCandidates) of the map's initial poses
// and observations, with a progress line at most every 5 s, and appends the
// accepted ones to map->loops (a = frame i, b = frame j, a_from_b = T_i_j
// with scale 1). `features`, `images` (grey, CV_8U) and `grey` (the same
// images as Image) are the frames', in map order; with alignment enabled, a
// PnP pose is refined by AlignLoop of the map's points hosted in i and kept
// only when that accepts it. Rebuilds the map's index (Map::RebuildIndex).
LoopReport MeasureLoops(const std::vector<LoopFeatures>& features,
                        const std::vector<cv::Mat>& images,
                        const std::vector<Image>& grey,
                        const LoopClosureOptions& options, Map* map);

}  // namespace importer
}  // namespace dpba
