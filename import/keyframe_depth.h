// The depth of a keyframe's pixels, from whichever source the sequence has
// (a stereo pair, import/stereo_depth.h, or a depth image registered
// to the image), and the selection of the keyframe's points with depth.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "common/geometry/camera.h"
#include "common/geometry/geometry.h"
#include "common/geometry/point_selection.h"

namespace dpba {
namespace importer {

class KeyframeDepth {
 public:
  virtual ~KeyframeDepth() = default;
  // The point seen at pixel `uv` of the keyframe's (left) image, in camera
  // coordinates; nullopt where the source has no depth.
  virtual std::optional<Vec3> PointAt(const Vec2& uv) const = 0;
  // 1/|PointAt| (the map's inv_dist along the unit bearing), nullopt as
  // above.
  std::optional<double> InverseDistanceAt(const Vec2& uv) const;
};

// Whether `depth_scale`, a depth image's value per metre, is finite and
// > 0; otherwise false with "depth_scale must be finite and > 0, got
// <value>" in *why. The one rule of DepthImage, ReadFolderSequence and
// dpba_import's --depth_scale.
bool CheckDepthScale(double depth_scale, std::string* why);

// A depth image in the TUM RGB-D convention, registered to the camera's
// image: 16-bit single channel of the camera's size, z-depth in metres =
// value / depth_scale (TUM: 5000), 0 = no depth. A pixel takes the depth
// of its nearest depth pixel, along its bearing (the camera's exact
// unprojection) scaled to that z.
class DepthImage : public KeyframeDepth {
 public:
  // Throws std::invalid_argument when `depth` is not CV_16UC1 of the
  // camera's size or CheckDepthScale rejects depth_scale.
  DepthImage(const Camera& camera, cv::Mat depth, double depth_scale);

  std::optional<Vec3> PointAt(const Vec2& uv) const override;

 private:
  Camera camera_;
  cv::Mat depth_;
  double depth_scale_ = 0.0;
};

// A selected pixel of a keyframe and its inverse distance.
struct DepthPoint {
  Vec2 uv = Vec2::Zero();
  double inv_dist = 0.0;
};

struct KeyframePoints {
  std::vector<DepthPoint> points;  // the selected pixels with a depth
  int num_selected = 0;            // selected pixels, with depth or not
};

// The DSO-style point selection (common/geometry/point_selection.h) on the
// keyframe's (left) image, keeping the pixels that `depth` gives a depth.
KeyframePoints SelectPointsWithDepth(const cv::Mat& image,
                                     const KeyframeDepth& depth,
                                     const PointSelectionOptions& options,
                                     uint64_t random_seed);

}  // namespace importer
}  // namespace dpba
