// An odometry-like drift of a trajectory: the true relative motions composed
// with small perturbations (a random walk, so the error grows along the
// path), then a small independent noise per frame. Per step k >= 1, with
// (R, t) = world_from_cam_{k-1}^-1 world_from_cam_k the true relative motion:
//   sigma_k = sigma_{k-1} exp(N(0, scale_sigma^2)), sigma_0 = 1,
//   t_k = t + N(0, (translation_sigma |t|)^2 I),
//   R_k = R ExpSO3(N(0, rotation_sigma^2 I)),
//   drifted_k = drifted_{k-1} (R_k, sigma_k t_k), drifted_0 = world_from_cam_0.
// Then each frame k >= 0 gets its rotation times
// ExpSO3(N(0, frame_rotation_sigma^2 I)) and its centre plus
// N(0, frame_translation_sigma^2 I). The walk draws from Stream::kDrift, the
// per-frame noise from Stream::kFrameNoise (random.h), so neither changes
// the other.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/geometry/geometry.h"

namespace dpba {
namespace synth {

struct OdometryDriftOptions {
  double rotation_sigma_deg = 0.0;        // deg per step, per axis, [0, 10]
  double translation_sigma = 0.0;         // fraction of the step length, [0, 1]
  double scale_sigma = 0.0;               // log scale per step, [0, 0.5]
  double frame_rotation_sigma_deg = 0.0;  // deg per frame, per axis, [0, 10]
  double frame_translation_sigma = 0.0;   // m per frame, per axis, >= 0

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("rotation_sigma_deg", &rotation_sigma_deg,
      "deg per step and axis, rotation random walk, [0, 10]");
    v("translation_sigma", &translation_sigma,
      "translation noise per step, as a fraction of the step length, [0, 1]");
    v("scale_sigma", &scale_sigma, "log-scale random walk per step, [0, 0.5]");
    v("frame_rotation_sigma_deg", &frame_rotation_sigma_deg,
      "deg per axis, rotation noise of each frame (not accumulated), "
      "[0, 10]");
    v("frame_translation_sigma", &frame_translation_sigma,
      "m per axis, noise of each camera centre (not accumulated), >= 0");
  }
  bool Check(std::string* why) const;
};

struct OdometryDrift {
  std::vector<SE3> world_from_cam;  // drifted, in the input's order
  std::vector<double> scale;        // sigma_k of the walk
};

// The drifted trajectory of the true `world_from_cam`, from `seed`.
// Throws std::invalid_argument when the options fail Check().
OdometryDrift DriftTrajectory(const std::vector<SE3>& world_from_cam,
                              const OdometryDriftOptions& options,
                              uint64_t seed);

// For testing an import against ground truth (dpba_import's drift.* keys):
// the drift above of the given poses with its seed, without scale drift
// (the depth of an import is metric). All sigmas 0: the poses as given.
struct PoseDriftOptions {
  double rotation_sigma_deg = 0.0;        // deg per step, per axis, [0, 10]
  double translation_sigma = 0.0;         // fraction of the step, [0, 1]
  double frame_rotation_sigma_deg = 0.0;  // deg per frame, per axis, [0, 10]
  double frame_translation_sigma = 0.0;   // m per frame, per axis, >= 0
  int64_t seed = 1;                       // >= 0

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("rotation_sigma_deg", &rotation_sigma_deg,
      "deg per step and axis, rotation random walk, [0, 10]");
    v("translation_sigma", &translation_sigma,
      "translation random walk per step, as a fraction of the step length, "
      "[0, 1]");
    v("frame_rotation_sigma_deg", &frame_rotation_sigma_deg,
      "deg per axis, rotation noise of each pose (not accumulated), [0, 10]");
    v("frame_translation_sigma", &frame_translation_sigma,
      "m per axis, noise of each camera centre (not accumulated), >= 0");
    v("seed", &seed, "random seed of the drift, >= 0");
  }
  bool Check(std::string* why) const;
  bool Enabled() const;  // any sigma > 0
  OdometryDriftOptions ToOdometryDrift() const;
};

// `world_from_cam` drifted by `options` (DriftTrajectory with its seed).
// Throws std::invalid_argument when the options fail Check().
std::vector<SE3> DriftPoses(const std::vector<SE3>& world_from_cam,
                            const PoseDriftOptions& options);

}  // namespace synth
}  // namespace dpba
