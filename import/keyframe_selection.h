// Keyframes from a dense image sequence, as DSO decides them (Engel et al.,
// TPAMI 2018, sec. 3.1): the points of the last keyframe, projected with the
// poses into a new image, give the RMS optical flow f (full motion), the RMS
// flow without rotation f_t (the parallax that triangulates) and the
// brightness change a (the median ratio of the grey levels there to those
// at the points' host pixels). A new keyframe is made when
//   f_t / max_translation_flow_px + f / max_flow_px + |ln a| /
//   max_log_brightness_change > 1,
// the flows scaled to a 640x480 image, DSO's weighted sum; or every n-th
// image when `every` is set.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/geometry/camera.h"
#include "common/geometry/geometry.h"
#include "common/geometry/image.h"

namespace dpba {
namespace importer {

struct KeyframeSelectionOptions {
  // Every n-th image becomes a keyframe, >= 0; 0: DSO's rule below.
  int every = 0;
  // DSO's thresholds (setting_maxShiftWeightT = 0.04, RT = 0.02 of
  // 640 + 480, setting_maxAffineWeight = 2), > 0 each. (The defaults are
  // measured in docs/import.md "Keyframes".)
  double max_translation_flow_px = 25.0;
  double max_flow_px = 50.0;
  double max_log_brightness_change = 0.5;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("every", &every,
      "make every n-th image a keyframe (1: every image), >= 0; 0: by the "
      "flow and brightness rule");
    v("max_translation_flow_px", &max_translation_flow_px,
      "px in a 640x480 image, RMS flow without rotation of the last "
      "keyframe's points that alone makes a keyframe, > 0");
    v("max_flow_px", &max_flow_px,
      "px in a 640x480 image, RMS flow of the last keyframe's points that "
      "alone makes a keyframe, > 0");
    v("max_log_brightness_change", &max_log_brightness_change,
      "|ln| of the brightness ratio to the last keyframe that alone makes a "
      "keyframe, > 0");
  }
  bool Check(std::string* why) const;
};

// The points of a keyframe that a new image is compared with: each one's
// host pixel, its grey level there and its position in the keyframe's
// camera coordinates.
struct KeyframeReference {
  SE3 cam_from_world;
  std::vector<Vec2> uv;
  std::vector<float> intensity;
  std::vector<Vec3> point_cam;
};

// The motion of a new image against the reference keyframe: RMS flows in
// px of the image, ln of the brightness ratio (0 when no point lands in
// the image) and how many points projected.
struct FrameMotion {
  double flow_px = 0.0;
  double translation_flow_px = 0.0;
  double log_brightness_change = 0.0;
  int num_points = 0;
};

// The flows of the reference's points into the image at `cam_from_world`
// (the camera's projection; points it cannot project are left out) and
// their brightness ratio where they land inside `image`.
FrameMotion MeasureMotion(const KeyframeReference& reference,
                          const SE3& cam_from_world, const Image& image,
                          const Camera& camera);

// DSO's rule above on `motion`, for a camera of the given size. Also true
// when no reference point projects into the image.
bool PassesKeyframeThreshold(const FrameMotion& motion,
                             const KeyframeSelectionOptions& options,
                             const Camera& camera);

}  // namespace importer
}  // namespace dpba
