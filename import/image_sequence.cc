#include "import/image_sequence.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/map/trajectory.h"
#include "common/util/error.h"
#include "common/util/options.h"
#include "import/euroc_calibration.h"
#include "import/keyframe_depth.h"

namespace dpba {
namespace importer {
namespace {

namespace fs = std::filesystem;

double Seconds(int64_t timestamp_ns) { return 1e-9 * timestamp_ns; }

// The index of the element of `stamps` (sorted) nearest to `t`, or -1 when
// none is within `tolerance`.
int64_t Nearest(const std::vector<double>& stamps, double t, double tolerance) {
  const auto it = std::lower_bound(stamps.begin(), stamps.end(), t);
  int64_t best = -1;
  double best_difference = tolerance;
  for (auto c : {it, it == stamps.begin() ? it : it - 1}) {
    if (c == stamps.end()) continue;
    const double difference = std::abs(*c - t);
    if (difference <= best_difference) {
      best_difference = difference;
      best = c - stamps.begin();
    }
  }
  return best;
}

}  // namespace

bool AssociationOptions::Check(std::string* why) const {
  return CheckField(max_time_difference > 0.0, "max_time_difference", "> 0",
                    max_time_difference, why);
}

std::vector<SequenceImage> ListImages(const std::string& directory) {
  if (!fs::is_directory(directory)) {
    ThrowInputError(directory, 0, "", "image directory not found");
  }
  std::vector<SequenceImage> images;
  for (const fs::directory_entry& entry : fs::directory_iterator(directory)) {
    const fs::path& path = entry.path();
    if (path.extension() != ".png" && path.extension() != ".jpg") continue;
    const std::string stem = path.stem().string();
    int64_t timestamp_ns = 0;
    const char* end = stem.data() + stem.size();
    const auto [parsed_end, error] =
        std::from_chars(stem.data(), end, timestamp_ns);
    if (stem.empty() || stem[0] == '-' || error != std::errc() ||
        parsed_end != end) {
      ThrowInputError(path.string(), 0, "",
                      "image name is not <timestamp_ns>.png or .jpg");
    }
    images.push_back({timestamp_ns, path.string()});
  }
  if (images.empty()) {
    ThrowInputError(directory, 0, "", "no <timestamp_ns>.png or .jpg images");
  }
  std::sort(images.begin(), images.end(),
            [](const SequenceImage& a, const SequenceImage& b) {
              return a.timestamp_ns < b.timestamp_ns;
            });
  for (size_t i = 1; i < images.size(); ++i) {
    if (images[i].timestamp_ns == images[i - 1].timestamp_ns) {
      ThrowInputError(images[i].path, 0, "",
                      "same timestamp as " + images[i - 1].path);
    }
  }
  return images;
}

Association AssociatePoses(const std::vector<SequenceImage>& images,
                           const std::vector<TimedPose>& poses,
                           const std::string& poses_file,
                           const AssociationOptions& options) {
  std::vector<TimedPose> sorted = poses;
  std::sort(sorted.begin(), sorted.end(),
            [](const TimedPose& a, const TimedPose& b) {
              return a.timestamp < b.timestamp;
            });
  std::vector<double> stamps;
  for (const TimedPose& pose : sorted) stamps.push_back(pose.timestamp);
  Association association;
  for (const SequenceImage& image : images) {
    const int64_t k = Nearest(stamps, Seconds(image.timestamp_ns),
                              options.max_time_difference);
    if (k >= 0) {
      association.images.push_back({image, sorted[k].world_from_cam});
    } else if (options.skip_images_without_pose) {
      ++association.num_skipped;
    } else {
      ThrowInputError(image.path, 0, "",
                      "no pose in " + poses_file + " within " +
                          FormatDouble(options.max_time_difference) +
                          " s of the image's timestamp");
    }
  }
  return association;
}

std::vector<SequenceImage> MatchImages(const std::vector<PosedImage>& left,
                                       const std::vector<SequenceImage>& other,
                                       double max_time_difference,
                                       const std::string& kind) {
  std::vector<double> stamps;
  for (const SequenceImage& image : other) {
    stamps.push_back(Seconds(image.timestamp_ns));
  }
  std::vector<SequenceImage> matched;
  for (const PosedImage& image : left) {
    const int64_t k =
        Nearest(stamps, Seconds(image.image.timestamp_ns), max_time_difference);
    if (k < 0) {
      ThrowInputError(image.image.path, 0, "",
                      "no " + kind + " within " +
                          FormatDouble(max_time_difference) +
                          " s of the image's timestamp");
    }
    matched.push_back(other[k]);
  }
  return matched;
}

cv::Mat LoadGreyImage(const std::string& path, const Camera& camera) {
  const cv::Mat image = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (image.empty()) ThrowInputError(path, 0, "", "cannot read the image");
  const std::string mismatch =
      camera.ImageSizeMismatch(path, image.cols, image.rows);
  if (!mismatch.empty()) ThrowInputError(path, 0, "", mismatch);
  return image;
}

cv::Mat LoadDepthImage(const std::string& path, const Camera& camera) {
  const cv::Mat image = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (image.empty()) ThrowInputError(path, 0, "", "cannot read the image");
  if (image.type() != CV_16UC1) {
    ThrowInputError(path, 0, "",
                    "a depth image must be 16-bit single channel, this has " +
                        std::to_string(image.channels()) + " channel(s) of " +
                        std::to_string(8 * image.elemSize1()) + " bit");
  }
  const std::string mismatch =
      camera.ImageSizeMismatch(path, image.cols, image.rows);
  if (!mismatch.empty()) ThrowInputError(path, 0, "", mismatch);
  return image;
}

Sequence ReadFolderSequence(const FolderSequence& folders,
                            const AssociationOptions& options) {
  Sequence sequence;
  const bool rgbd = !folders.depth_images.empty();
  std::string why;
  if (rgbd && !CheckDepthScale(folders.depth_scale, &why)) {
    throw std::invalid_argument(why);
  }
  const EurocCamera left = ReadCalibration(folders.left_calibration);
  sequence.camera = left.camera;
  const Association association =
      AssociatePoses(ListImages(folders.left_images), ReadTum(folders.poses),
                     folders.poses, options);
  sequence.num_images_without_pose = association.num_skipped;
  std::vector<SequenceImage> depth_images;
  if (rgbd) {
    sequence.depth_source = DepthSource::kDepthImages;
    sequence.depth_scale = folders.depth_scale;
    depth_images =
        MatchImages(association.images, ListImages(folders.depth_images),
                    options.max_time_difference, "depth image");
  } else {
    sequence.depth_source = DepthSource::kStereo;
    depth_images =
        MatchImages(association.images, ListImages(folders.right_images),
                    options.max_time_difference, "stereo image");
    const EurocCamera right = ReadCalibration(folders.right_calibration);
    sequence.stereo = StereoCamera{
        right.camera, RightFromLeft(left, folders.left_calibration, right,
                                    folders.right_calibration)};
  }
  for (size_t i = 0; i < association.images.size(); ++i) {
    const PosedImage& posed = association.images[i];
    sequence.frames.push_back({posed.image.timestamp_ns, posed.image.path,
                               depth_images[i].path, posed.world_from_cam});
  }
  if (!folders.groundtruth.empty()) {
    sequence.groundtruth = ReadTum(folders.groundtruth);
  }
  return sequence;
}

}  // namespace importer
}  // namespace dpba
