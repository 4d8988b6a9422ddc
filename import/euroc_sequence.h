// A EuRoC MAV dataset folder as published (Burri et al., IJRR 2016), its
// mav0/: per camera camN/data.csv ("#timestamp [ns],filename", the file in
// camN/data/) and camN/sensor.yaml (import/euroc_calibration.h), and
// state_groundtruth_estimate0/data.csv, the body's (IMU's) pose in the
// world: "timestamp [ns], p_RS_R xyz, q_RS_R wxyz", then velocity and
// biases, 17 columns.
#pragma once

#include <string>

#include "import/image_sequence.h"
#include "import/sequence.h"

namespace dpba {
namespace importer {

struct EurocSequenceOptions {
  // s, longest time between the two ground-truth samples (200 Hz) that a
  // pose is interpolated between, > 0.
  double max_groundtruth_gap = 0.1;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("max_groundtruth_gap", &max_groundtruth_gap,
      "s, longest gap between two ground-truth samples interpolated over, "
      "> 0");
  }
  bool Check(std::string* why) const;
};

// The stereo sequence in `mav0_folder`: the cam0 images of cam0/data.csv,
// each with the cam1 image of its timestamp (within
// association.max_time_difference, MatchImages), the cameras of their
// sensor.yaml and right_from_left = inv(T_BS_cam1) * T_BS_cam0. The ground
// truth of cam0 is world_from_cam0 = world_from_body * T_BS_cam0, the body
// pose interpolated at the cam0 stamps (InterpolatePose). The pose to start
// from is that of the TUM trajectory of cam0 `poses_path` nearest in time
// (AssociatePoses), or, when `poses_path` is empty, the ground truth, which
// may be missing when `poses_path` is given. Throws InputError naming the
// file and the line on a malformed row, a listed image that does not exist
// or a repeated stamp, naming a missing data.csv or sensor.yaml, and as
// SetStartingPoses (import/tum_sequence.h) and MatchImages;
// std::invalid_argument when the options fail Check().
Sequence ReadEurocSequence(const std::string& mav0_folder,
                           const std::string& poses_path,
                           const EurocSequenceOptions& options,
                           const AssociationOptions& association);

}  // namespace importer
}  // namespace dpba
