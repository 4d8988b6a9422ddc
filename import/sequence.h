// A calibrated image sequence as the importer takes it, whatever layout it
// was read from (import/image_sequence.h: folders of <timestamp_ns> images
// and a TUM trajectory; import/tum_sequence.h: a TUM RGB-D sequence as
// published; import/euroc_sequence.h: a EuRoC MAV mav0/ folder as
// published): the camera of the images, where their depth comes from, and
// every image in time order with the pose to start from.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/geometry/camera.h"
#include "common/geometry/geometry.h"
#include "common/map/map.h"

namespace dpba {
namespace importer {

enum class DepthSource {
  kStereo,       // a rectified stereo pair per image (import/stereo_depth.h)
  kDepthImages,  // a depth image registered to each image (DepthImage)
};

// The stereo pair's second camera and its pose: cam1_from_cam0 =
// inv(T_BS_cam1) * T_BS_cam0 for EuRoC.
struct StereoCamera {
  Camera camera;
  SE3 right_from_left;
};

struct SequenceFrame {
  int64_t timestamp_ns = 0;
  std::string image;  // the (left) image file; colour is read as grey
  // The depth source's file for this image: the right image of the stereo
  // pair, or the 16-bit depth image.
  std::string depth;
  SE3 world_from_cam;  // the pose to start from, camera-to-world
};

struct Sequence {
  Camera camera;  // of the (left) images
  DepthSource depth_source = DepthSource::kStereo;
  std::optional<StereoCamera> stereo;  // with DepthSource::kStereo
  double depth_scale = 0.0;  // kDepthImages: value per metre (TUM: 5000)
  std::vector<SequenceFrame> frames;  // by timestamp, at least one
  // The reference trajectory of the (left) camera at the images' stamps
  // (camera-to-world); empty when the layout has none.
  std::vector<TimedPose> groundtruth;
  int num_images_without_pose = 0;  // skipped, when skipping is allowed
  // Dropped for want of a depth image near their stamp (TUM RGB-D lists).
  int num_images_without_depth = 0;
};

}  // namespace importer
}  // namespace dpba
