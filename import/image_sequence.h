// The images of a calibrated sequence, one folder per camera with files
// named <timestamp_ns>.png or <timestamp_ns>.jpg, and their association
// with a TUM trajectory by timestamp; the Sequence (import/sequence.h) of
// such folders.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/geometry/camera.h"
#include "common/map/map.h"
#include "import/sequence.h"

namespace cv {
class Mat;
}

namespace dpba {
namespace importer {

struct SequenceImage {
  int64_t timestamp_ns = 0;
  std::string path;
};

// The images in `directory`, sorted by timestamp; files with another
// extension are ignored. Throws InputError naming the directory when it is
// missing or holds no image, and naming the file when its name is not a
// timestamp or repeats one.
std::vector<SequenceImage> ListImages(const std::string& directory);

struct AssociationOptions {
  double max_time_difference = 1e-3;  // s, image to pose, > 0
  bool skip_images_without_pose = false;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("max_time_difference", &max_time_difference,
      "s, largest time between an image and its pose, > 0");
    v("skip_images_without_pose", &skip_images_without_pose,
      "drop images without a pose (else an error naming the image)");
  }
  bool Check(std::string* why) const;
};

struct PosedImage {
  SequenceImage image;
  SE3 world_from_cam;
};

struct Association {
  std::vector<PosedImage> images;  // in image order
  int num_skipped = 0;             // images without a pose, when skipped
};

// Pairs each image with the pose of nearest timestamp in `poses`
// (camera-to-world, from `poses_file`), within max_time_difference. An image
// without one is an InputError naming the image, unless
// skip_images_without_pose.
Association AssociatePoses(const std::vector<SequenceImage>& images,
                           const std::vector<TimedPose>& poses,
                           const std::string& poses_file,
                           const AssociationOptions& options);

// The image of `other` (e.g. the right images of a stereo pair, "stereo
// image") with the timestamp of each image of `left`, within
// max_time_difference; throws InputError naming the left image that has
// none and `kind`.
std::vector<SequenceImage> MatchImages(const std::vector<PosedImage>& left,
                                       const std::vector<SequenceImage>& other,
                                       double max_time_difference,
                                       const std::string& kind);

// The image at `path` as 8-bit grey. Throws InputError naming the image
// when it cannot be read or its size differs from the camera's.
cv::Mat LoadGreyImage(const std::string& path, const Camera& camera);
// The depth image at `path` as it is stored (CV_16UC1). Throws InputError
// naming the image when it cannot be read, is not 16-bit single channel or
// its size differs from the camera's.
cv::Mat LoadDepthImage(const std::string& path, const Camera& camera);

// Where a sequence of image folders is: the (left) image folder and its
// calibration (a EuRoC sensor.yaml, or a YAML with a map.yaml camera block),
// the depth source, the (left) camera's poses (TUM, camera-to-world) and
// optionally its reference trajectory. The depth comes from the right
// images and their sensor.yaml, or, when depth_images is set, from depth
// images registered to the left ones; both folders are matched to the left
// images by timestamp.
struct FolderSequence {
  std::string left_images, right_images;
  std::string left_calibration, right_calibration;
  std::string depth_images;
  double depth_scale = 0.0;  // value per metre, finite and > 0 (TUM: 5000)
  std::string poses;
  std::string groundtruth;  // optional
};

// Reads the calibration, lists the images and pairs them with their poses
// and depth source's images. Throws InputError naming the file (and line,
// field) on bad input, std::invalid_argument when depth_images is set and
// CheckDepthScale rejects depth_scale.
Sequence ReadFolderSequence(const FolderSequence& folders,
                            const AssociationOptions& options);

}  // namespace importer
}  // namespace dpba
