// Photometric refinement of a loop-closure edge: the relative pose that a
// PnP from ORB matches gives (loop_closure.h) is refined by direct image
// alignment of the host keyframe's points, at their depth, into the
// other keyframe, coarse to fine over an image pyramid, as direct odometry
// tracks a frame against a keyframe (DSO's pattern N_q, Huber weights,
// affine brightness a, b of eq. (2)). Feature positions and depth at
// corners limit the PnP; the alignment uses every point's pattern (on
// EuRoC V1_01 the median error of the loops against ground truth drops
// from 1.14 deg and 7.8 cm to 0.69 deg and 5.3 cm, loop_closure_test).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/geometry/camera.h"
#include "common/geometry/geometry.h"
#include "common/geometry/image.h"

namespace dpba {
namespace importer {

struct LoopAlignmentOptions {
  bool enabled = true;
  int pyramid_levels = 3;    // >= 1; level l has 2^-l of the resolution
  int max_iterations = 30;   // Gauss-Newton iterations per level, >= 1
  double huber_gamma = 9.0;  // grey levels, Huber threshold, > 0
  // Accepted when at least this fraction of the host's pattern pixels
  // lands in the other image with a residual within huber_gamma, in [0, 1].
  double min_inlier_fraction = 0.15;
  // Largest change from the PnP pose that is accepted: a larger one is a
  // different minimum, not a refinement.
  double max_rotation_change_deg = 3.0;  // > 0
  double max_translation_change = 0.15;  // m, > 0

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("enabled", &enabled,
      "refine each PnP pose by direct alignment of the host's points "
      "(false: keep the PnP pose)");
    v("pyramid_levels", &pyramid_levels,
      "levels of the coarse-to-fine image pyramid, >= 1");
    v("max_iterations", &max_iterations,
      "Gauss-Newton iterations per pyramid level, >= 1");
    v("huber_gamma", &huber_gamma, "grey levels, Huber threshold, > 0");
    v("min_inlier_fraction", &min_inlier_fraction,
      "pattern pixels within huber_gamma at the end that an edge needs, "
      "in [0, 1]");
    v("max_rotation_change_deg", &max_rotation_change_deg,
      "deg, largest rotation from the PnP pose that is accepted, > 0");
    v("max_translation_change", &max_translation_change,
      "m, largest translation from the PnP pose that is accepted, > 0");
  }
  bool Check(std::string* why) const;
};

// A keyframe's points for the alignment: host pixel and inverse distance
// along the bearing of the host pixel (the map's convention).
struct AlignmentPoints {
  std::vector<Vec2> uv;
  std::vector<double> inv_dist;
};

struct LoopAlignment {
  std::optional<SE3> j_from_i;  // nullopt when not accepted
  double inlier_fraction = 0.0;
  double rotation_change_deg = 0.0;  // from the start
  double translation_change = 0.0;   // m
};

// Aligns `points_i` of keyframe i (image_i) into image_j from
// j_from_i_start. `camera` is both keyframes' camera.
LoopAlignment AlignLoop(const Image& image_i, const AlignmentPoints& points_i,
                        const cv::Mat& image_j, const Camera& camera,
                        const SE3& j_from_i_start,
                        const LoopAlignmentOptions& options);

}  // namespace importer
}  // namespace dpba
