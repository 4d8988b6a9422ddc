// A map in the dpba format (docs/map_format.md) from a calibrated image
// sequence (import/sequence.h) with stereo pairs or registered depth images:
// the keyframes are chosen among the images (import/keyframe_selection.h),
// their selected points take their depth (import/keyframe_depth.h), and a
// point is observed in the keyframes near its host that see it. Loop
// closures, when enabled, join keyframes that the poses place at one spot
// (import/loop_closure.h).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/geometry/image.h"
#include "common/geometry/point_selection.h"
#include "common/map/map.h"
#include "import/keyframe_depth.h"
#include "import/keyframe_selection.h"
#include "import/loop_closure.h"
#include "import/sequence.h"
#include "import/stereo_depth.h"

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
  // Targets per point at most, >= 0; 0: all. (The default is measured in
  // docs/import.md "Observations".)
  int max_per_point = 8;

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
    v("max_per_point", &max_per_point,
      "targets a point keeps at most, the nearest in viewpoint first, >= 0; "
      "0: all");
  }
  bool Check(std::string* why) const;
};

struct MapBuilderOptions {
  KeyframeSelectionOptions keyframes;
  StereoDepthOptions stereo;
  PointSelectionOptions points;
  ObservationOptions observations;
  LoopClosureOptions loops;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("keyframes", &keyframes, "which images become keyframes");
    v("stereo", &stereo, "stereo depth");
    v("points", &points, "point selection per keyframe");
    v("observations", &observations, "targets of a point");
    v("loops", &loops, "loop-closure edges");
  }
  bool Check(std::string* why) const;
};

// The observations the geometry allowed, and those the target's depth or
// grey level dropped.
struct ObservationReport {
  int64_t candidates = 0;
  int64_t rejected_depth = 0;
  int64_t rejected_intensity = 0;
  int64_t rejected_bound = 0;        // beyond max_per_point
  int64_t without_target_depth = 0;  // kept without a depth check
};

// Wall time of the import's phases, s.
struct ImportTimes {
  double images = 0.0;         // reading the (left) images
  double keyframes = 0.0;      // the keyframe rule on each image
  double depth = 0.0;          // stereo matching or reading depth images
  double points = 0.0;         // point selection
  double loop_features = 0.0;  // ORB features
  double observations = 0.0;   // targets, checks and brightness offsets
  double loops = 0.0;          // candidates, PnP and alignment
};

// The map of a sequence and what its construction keeps of the keyframes:
// their images, depths and loop features.
struct ImportedMap {
  Map map;  // keyframes, points, observations, loops, camera, ground truth
  std::vector<cv::Mat> images;  // the keyframes' (left) images, map order
  std::vector<Image> grey;      // the same images for interpolation
  // The stereo rig that the stereo depths refer to (none with depth
  // images), on the heap so that moving the map keeps their reference.
  std::unique_ptr<StereoRig> stereo_rig;
  std::vector<std::unique_ptr<KeyframeDepth>> depths;  // map order
  std::vector<LoopFeatures> loop_features;  // map order, with loops enabled
  int num_images = 0;                       // images of the sequence looked at
  int num_selected = 0;  // selected pixels, with depth or not
  ObservationReport observations;
  LoopReport loops;  // all zero when loops are disabled
  ImportTimes times;
};

// The first half of a map: the keyframes among the sequence's images
// (options.keyframes) at the sequence's poses, each with its image, depth
// and points, and the ground truth. No observations yet: the keyframes'
// poses may be changed (a drift for tests) before ConnectKeyframes. Throws
// InputError naming the file on an unreadable image or one of the wrong
// size, std::invalid_argument when the options fail Check() or a depth
// image sequence's depth_scale fails CheckDepthScale.
ImportedMap ReadKeyframes(const Sequence& sequence,
                          const MapBuilderOptions& options);

// The second half, at the keyframes' poses in imported->map: the points'
// observations, the keyframes' brightness offsets and, when enabled, the
// loop closures (replacing any the map had); indexes the map.
void ConnectKeyframes(const MapBuilderOptions& options, ImportedMap* imported);

}  // namespace importer
}  // namespace dpba
