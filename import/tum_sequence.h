// A TUM RGB-D benchmark sequence folder as published (Sturm et al., IROS
// 2012, "File Formats"): rgb.txt and depth.txt list "timestamp filename"
// (seconds, the file relative to the folder, '#' comments), groundtruth.txt
// holds the motion capture at 100 Hz as a TUM trajectory (camera-to-world).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "common/geometry/camera.h"
#include "common/geometry/geometry.h"
#include "import/image_sequence.h"
#include "import/sequence.h"

namespace dpba {
namespace importer {

struct TumSequenceOptions {
  // s, largest |t_rgb - (t_depth + depth_time_offset)| of an image and its
  // depth image, > 0 (associate.py's max_difference).
  double max_depth_time_difference = 0.02;
  // s, added to the depth stamps before pairing, finite (associate.py's
  // offset).
  double depth_time_offset = 0.0;
  double depth_scale = 5000.0;  // depth image value per metre, > 0
  // s, longest time between the two mocap samples that a ground-truth pose
  // is interpolated between, > 0.
  double max_groundtruth_gap = 0.1;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("max_depth_time_difference", &max_depth_time_difference,
      "s, largest time between an image and its depth image, > 0");
    v("depth_time_offset", &depth_time_offset,
      "s, added to the depth images' stamps before pairing");
    v("depth_scale", &depth_scale,
      "depth image value per metre, finite and > 0");
    v("max_groundtruth_gap", &max_groundtruth_gap,
      "s, longest gap between two ground-truth samples interpolated over, "
      "> 0");
  }
  bool Check(std::string* why) const;
};

// The sequence in `folder`: each image of rgb.txt paired with a depth image
// of depth.txt as the benchmark's associate.py pairs them (of all pairs
// within max_depth_time_difference the nearest first, each stamp in one pair
// at most; images without one are dropped and counted), in `camera` (the
// layout has no calibration). The pose to start from is that of the TUM
// trajectory `poses_path` nearest in time (AssociatePoses), or, when
// `poses_path` is empty, the ground truth; the ground truth at the images'
// stamps is interpolated (InterpolatePose) in groundtruth.txt, which may be
// missing when `poses_path` is given. Throws InputError naming the file and
// the line on a malformed row, a listed file that does not exist or a
// repeated stamp, naming depth.txt when it pairs no image, and as
// SetStartingPoses; std::invalid_argument when the options fail Check().
Sequence ReadTumSequence(const std::string& folder, const Camera& camera,
                         const std::string& poses_path,
                         const TumSequenceOptions& options,
                         const AssociationOptions& association);

}  // namespace importer
}  // namespace dpba
