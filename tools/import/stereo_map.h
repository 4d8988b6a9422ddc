// A map in the dpba format (docs/map_format.md) from a calibrated stereo
// sequence, or an image sequence with registered depth images (RGB-D): each
// left image with a pose is a keyframe, its selected points take their
// depth (tools/import/keyframe_depth.h), and a point is observed in the
// keyframes near its host that see it. Loop closures, when enabled, join
// keyframes that the poses place at one spot (tools/import/loop_closure.h).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/map/map.h"
#include "tools/import/euroc_calibration.h"
#include "tools/import/image_sequence.h"
#include "tools/import/loop_closure.h"
#include "tools/import/stereo_depth.h"
#include "tools/synth/odometry_drift.h"
#include "tools/synth/point_selection.h"

namespace dpba {
namespace importer {

// Which keyframes observe a point: those within max_baseline of the host,
// where the views of the point differ by at most max_view_angle_deg and it
// projects inside the image, and which do not contradict it: where the target's
// own depth at the projection is much nearer or farther (occlusion, a wrong
// match) or the grey level there differs much from the host's (after the
// median difference of the host-target pair, their exposure change), the
// observation is dropped. A target without depth there keeps it.
// The pairs' median differences also give each keyframe's brightness
// offset b_i of eq. (2) (a_i = 0), in least squares with mean 0.
struct ObservationOptions {
  // Wide bounds and strict consistency checks: on EuRoC V1_01 at
  // ground-truth poses pba moved the poses by 11 mm ATE with these
  // defaults, against 83 mm with targets limited to 0.3 m and 20 deg and
  // checks of 20 grey levels + 1.5 px (56 components, 1.2 targets a point).
  double max_baseline = 5.0;         // m between host and target centres, > 0
  double max_view_angle_deg = 90.0;  // deg between the two rays, in (0, 180]
  double image_margin = 4.0;         // px from the image border, >= 0
  // |target's distance − the point's distance| / the point's, > 0.
  double max_depth_difference = 0.1;
  // Grey levels between the host pixel and its projection, after the
  // pair's median difference, > 0; plus max_shift_px times the target's
  // gradient there, the difference that so small a misalignment makes on an
  // edge, >= 0.
  double max_intensity_difference = 8.0;
  double max_shift_px = 0.5;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("max_baseline", &max_baseline,
      "m, largest distance of a target's centre from the host's, > 0");
    v("max_view_angle_deg", &max_view_angle_deg,
      "deg, largest angle at the point between host and target rays, "
      "in (0, 180]");
    v("image_margin", &image_margin,
      "px, smallest distance of the projection from the image border, >= 0");
    v("max_depth_difference", &max_depth_difference,
      "relative difference of the target's distance at the "
      "projection from the point's that drops the observation, > 0");
    v("max_intensity_difference", &max_intensity_difference,
      "grey levels between the host pixel and its projection (after the "
      "pair's median difference) that drop the observation, > 0");
    v("max_shift_px", &max_shift_px,
      "px, misalignment whose grey-level change (times the target's "
      "gradient) is tolerated on top, >= 0");
  }
  bool Check(std::string* why) const;
};

// For testing the pipeline against ground truth: a seeded, odometry-like
// drift of the given poses (tools/synth/odometry_drift.h), a smooth drift
// accumulating along the path plus small per-frame noise. No scale drift:
// the depth is metric. All sigmas 0: the poses as given.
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
  synth::OdometryDriftOptions ToOdometryDrift() const;
};

struct StereoMapOptions {
  AssociationOptions association;
  StereoDepthOptions stereo;
  synth::PointSelectionOptions points;
  ObservationOptions observations;
  LoopClosureOptions loops;
  PoseDriftOptions drift;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("association", &association, "images to poses");
    v("stereo", &stereo, "stereo depth");
    v("points", &points, "point selection per keyframe");
    v("observations", &observations, "targets of a point");
    v("loops", &loops, "loop-closure edges");
    v("drift", &drift, "drift of the given poses, for tests");
  }
  bool Check(std::string* why) const;
};

// Where the sequence is: the left image folder and its sensor.yaml, the
// depth source, the left camera's poses (TUM, camera-to-world). The depth
// comes from the right images and their sensor.yaml, or, when depth_images
// is set, from depth images registered to the left ones (KeyframeDepth's
// DepthImage), both folders matched to the left images by timestamp.
struct StereoSequence {
  std::string left_images, right_images;
  std::string left_calibration, right_calibration;
  std::string depth_images;
  double depth_scale = 0.0;  // value per metre, finite and > 0 (TUM: 5000)
  std::string poses;
};

// The observations the geometry allowed, and those the target's depth or
// grey level dropped.
struct ObservationReport {
  int64_t candidates = 0;
  int64_t rejected_depth = 0;
  int64_t rejected_intensity = 0;
  int64_t without_target_depth = 0;  // kept without a depth check
};

// Wall time of the import's phases, s.
struct ImportTimes {
  double images = 0.0;         // reading the left images
  double depth = 0.0;          // stereo matching or reading depth images
  double points = 0.0;         // point selection
  double loop_features = 0.0;  // ORB features
  double observations = 0.0;   // targets, checks and brightness offsets
  double loops = 0.0;          // candidates, PnP and alignment
};

struct StereoMap {
  Map map;  // frames (poses after options.drift), points, observations, camera
  std::vector<cv::Mat> images;  // the keyframes' left images, map order
  int num_skipped_images = 0;   // left images without a pose
  int num_selected = 0;         // selected pixels, with depth or not
  ObservationReport observations;
  LoopReport loops;  // all zero when loops are disabled
  ImportTimes times;
};

// Throws InputError naming the file (and line, field) on bad input,
// std::invalid_argument when depth_images is set and CheckDepthScale
// rejects depth_scale.
StereoMap BuildStereoMap(const StereoSequence& sequence,
                         const StereoMapOptions& options);

}  // namespace importer
}  // namespace dpba
