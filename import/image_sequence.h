// The images of a calibrated sequence and their association with poses by
// timestamp, as every layout's reader needs them: folders of
// <timestamp_ns>.png or .jpg files, image lists ("stamp file" rows, as TUM
// RGB-D and EuRoC MAV publish them), and the poses to start from; the
// Sequence (import/sequence.h) of such folders.
#pragma once

#include <cstdint>
#include <optional>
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

// The pieces the published layouts' readers share (import/tum_sequence.h,
// import/euroc_sequence.h).

// One image of an image list, and its line there.
struct ListedImage {
  SequenceImage image;
  double timestamp = 0.0;  // s, the listed stamp
  int line = 0;
};

enum class StampUnit { kSeconds, kNanoseconds };

// The images listed in `list_path`, rows "stamp<delimiter>file" with the
// file relative to `image_folder` ('#' lines and blank lines skipped),
// sorted by stamp. Throws InputError naming the list, the line and the
// field on a malformed row (a stamp in kNanoseconds must be an integer), a
// file that does not exist or a stamp listed twice.
std::vector<ListedImage> ReadImageList(const std::string& list_path,
                                       char delimiter, StampUnit unit,
                                       const std::string& image_folder);

// An image of a sequence, its depth source's file, and its ground-truth
// pose (camera-to-world) when the reference trajectory covers its stamp.
struct SequenceImageWithGroundtruth {
  SequenceImage image;
  std::string depth;
  std::optional<SE3> world_from_cam_groundtruth;
};

// Sets sequence->frames, groundtruth and num_images_without_pose from
// `images` (by timestamp): each frame starts from the pose of nearest
// timestamp in the TUM trajectory `poses_path` (AssociatePoses) or, when
// `poses_path` is empty, from its ground truth (from `groundtruth_file`).
// Throws InputError naming groundtruth_file when the ground truth is the
// start and covers none of the images, and naming an image without a pose
// to start from unless association.skip_images_without_pose;
// std::invalid_argument when `images` is empty.
void SetStartingPoses(const std::vector<SequenceImageWithGroundtruth>& images,
                      const std::string& poses_path,
                      const std::string& groundtruth_file,
                      const AssociationOptions& association,
                      Sequence* sequence);

}  // namespace importer
}  // namespace dpba
