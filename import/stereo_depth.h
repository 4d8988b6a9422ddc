// Depth of left-image pixels from a calibrated stereo pair: the pair is
// rectified (cv::stereoRectify), SGBM matches it both ways, and a disparity
// counts only where the left-to-right and right-to-left matches agree.
// A pair's depth is a KeyframeDepth (import/keyframe_depth.h) of the
// original left image.
#pragma once

#include <optional>
#include <string>
#include <utility>

#include <opencv2/core.hpp>

#include "common/geometry/camera.h"
#include "common/geometry/geometry.h"
#include "import/keyframe_depth.h"

namespace dpba {
namespace importer {

struct StereoDepthOptions {
  // px, SGBM's search range, a multiple of 16; on EuRoC, 96 reaches the
  // nearest objects (0.36 m: f B / 96 with the rectified f at alpha 1).
  int num_disparities = 96;
  int block_size = 5;             // px, odd, SGBM's matching block
  int uniqueness_ratio = 10;      // %, SGBM's margin of the best match, >= 0
  int speckle_window_size = 100;  // px, speckle filter region, 0: off
  int speckle_range = 2;          // px, disparity variation in a speckle
  double max_left_right_difference = 1.0;  // px, left-right check, >= 0
  double min_disparity = 1.0;  // px, smaller disparities are rejected, > 0
  // cv::stereoRectify's alpha: 0 keeps only valid rectified pixels, 1 keeps
  // every original pixel, so that points near the border get a depth too.
  double rectify_alpha = 1.0;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("num_disparities", &num_disparities,
      "px, SGBM's disparity search range, a positive multiple of 16");
    v("block_size", &block_size, "px, SGBM's matching block, odd, >= 1");
    v("uniqueness_ratio", &uniqueness_ratio,
      "%, SGBM's margin of the best match over the second best, >= 0");
    v("speckle_window_size", &speckle_window_size,
      "px, largest speckle region removed, 0 disables the filter");
    v("speckle_range", &speckle_range,
      "px, disparity variation inside one speckle region, >= 1");
    v("max_left_right_difference", &max_left_right_difference,
      "px, largest difference of left-to-right and right-to-left "
      "disparity, >= 0");
    v("min_disparity", &min_disparity,
      "px, smaller disparities (far or unmatched) are rejected, > 0");
    v("rectify_alpha", &rectify_alpha,
      "cv::stereoRectify's alpha in [0, 1]: 0 keeps only valid pixels");
  }
  bool Check(std::string* why) const;
};

// The rectification of one stereo rig, and the depth of its image pairs.
class StereoRig {
 public:
  // `right_from_left` maps left-camera coordinates to right-camera ones.
  // Both cameras must be radtan or pinhole of the same size.
  StereoRig(const Camera& left, const Camera& right, const SE3& right_from_left,
            const StereoDepthOptions& options);

  // Left-image disparity of a pair of 8-bit grey images (the cameras'
  // size), in rectified pixels: CV_32F, 0 where rejected.
  cv::Mat ComputeDisparity(const cv::Mat& left, const cv::Mat& right) const;

  // The point seen at pixel `uv_left` of the original left image, in
  // left-camera coordinates, from `disparity` (ComputeDisparity's); nullopt
  // when the pixel leaves the rectified image or has no disparity.
  std::optional<Vec3> PointAt(const cv::Mat& disparity,
                              const Vec2& uv_left) const;

  double baseline() const { return baseline_; }  // m (in pose units)
  double focal() const { return focal_; }        // px, rectified

 private:
  Camera left_;
  StereoDepthOptions options_;
  cv::Matx33d rect_from_left_;   // R1
  cv::Matx33d rect_from_right_;  // R2
  double focal_ = 0.0;
  double cx_ = 0.0;
  double cy_ = 0.0;
  double baseline_ = 0.0;
  cv::Mat left_map_x_, left_map_y_, right_map_x_, right_map_y_;
};

// The depth of one pair: the rig and the pair's disparity
// (StereoRig::ComputeDisparity); the rig must outlive it.
class StereoPairDepth : public KeyframeDepth {
 public:
  StereoPairDepth(const StereoRig& rig, cv::Mat disparity)
      : rig_(&rig), disparity_(std::move(disparity)) {}

  std::optional<Vec3> PointAt(const Vec2& uv_left) const override {
    return rig_->PointAt(disparity_, uv_left);
  }

 private:
  const StereoRig* rig_;
  cv::Mat disparity_;
};

}  // namespace importer
}  // namespace dpba
