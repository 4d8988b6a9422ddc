#include "import/image_sequence.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "common/map/trajectory.h"
#include "common/util/error.h"
#include "common/util/file_util.h"
#include "common/util/options.h"
#include "import/euroc_calibration.h"
#include "import/keyframe_depth.h"

namespace dpba {
namespace importer {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kImageListColumns = {"timestamp", "filename"};

// Seconds whose nanoseconds fit an int64_t.
constexpr double kMaxSeconds = 9.2e9;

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

std::vector<ListedImage> ReadImageList(const std::string& list_path,
                                       char delimiter, StampUnit unit,
                                       const std::string& image_folder) {
  std::vector<ListedImage> images;
  for (const TextRow& text_row : ReadTextRows(list_path, delimiter, '#')) {
    const RowParser row(list_path, text_row, kImageListColumns,
                        kImageListColumns.size());
    ListedImage listed;
    listed.line = row.line();
    if (unit == StampUnit::kSeconds) {
      listed.timestamp = row.Double(0);
      if (!(listed.timestamp >= 0.0 && listed.timestamp <= kMaxSeconds)) {
        row.Fail(0, "expected seconds in [0, " + FormatDouble(kMaxSeconds) +
                        "], got " + row.Text(0));
      }
      listed.image.timestamp_ns = std::llround(listed.timestamp * 1e9);
    } else {
      listed.image.timestamp_ns = row.Id(0);
      listed.timestamp = Seconds(listed.image.timestamp_ns);
    }
    listed.image.path = (fs::path(image_folder) / row.Text(1)).string();
    if (!IsRegularFile(listed.image.path)) {
      row.Fail(1, "image file not found: " + listed.image.path);
    }
    images.push_back(std::move(listed));
  }
  if (images.empty()) ThrowInputError(list_path, 0, "", "lists no image");
  std::stable_sort(images.begin(), images.end(),
                   [](const ListedImage& a, const ListedImage& b) {
                     return a.image.timestamp_ns < b.image.timestamp_ns;
                   });
  for (size_t i = 1; i < images.size(); ++i) {
    if (images[i].image.timestamp_ns == images[i - 1].image.timestamp_ns) {
      const auto [first, second] =
          std::minmax(images[i - 1].line, images[i].line);
      ThrowInputError(list_path, second, "timestamp",
                      "the same stamp as line " + std::to_string(first));
    }
  }
  return images;
}

void SetStartingPoses(const std::vector<SequenceImageWithGroundtruth>& images,
                      const std::string& poses_path,
                      const std::string& groundtruth_file,
                      const AssociationOptions& association,
                      Sequence* sequence) {
  if (images.empty()) throw std::invalid_argument("SetStartingPoses: no image");
  sequence->frames.clear();
  sequence->groundtruth.clear();
  sequence->num_images_without_pose = 0;
  const auto add_frame = [sequence](const SequenceImageWithGroundtruth& image,
                                    const SE3& world_from_cam) {
    sequence->frames.push_back({image.image.timestamp_ns, image.image.path,
                                image.depth, world_from_cam});
    if (image.world_from_cam_groundtruth) {
      sequence->groundtruth.push_back({Seconds(image.image.timestamp_ns),
                                       *image.world_from_cam_groundtruth});
    }
  };
  if (!poses_path.empty()) {
    std::vector<SequenceImage> plain;
    for (const SequenceImageWithGroundtruth& image : images) {
      plain.push_back(image.image);
    }
    const Association posed =
        AssociatePoses(plain, ReadTum(poses_path), poses_path, association);
    if (posed.images.empty()) {
      ThrowInputError(poses_path, 0, "",
                      "no pose within " +
                          FormatDouble(association.max_time_difference) +
                          " s of any image's timestamp");
    }
    // The posed images are those of `images` with a pose, in order.
    size_t k = 0;
    for (const PosedImage& image : posed.images) {
      while (images[k].image.timestamp_ns != image.image.timestamp_ns) ++k;
      add_frame(images[k++], image.world_from_cam);
    }
    sequence->num_images_without_pose = posed.num_skipped;
    return;
  }
  if (std::none_of(images.begin(), images.end(),
                   [](const SequenceImageWithGroundtruth& image) {
                     return image.world_from_cam_groundtruth.has_value();
                   })) {
    ThrowInputError(
        groundtruth_file, 0, "",
        "covers none of the " + std::to_string(images.size()) +
            " images' timestamps (" +
            FormatFixed(Seconds(images.front().image.timestamp_ns)) + " to " +
            FormatFixed(Seconds(images.back().image.timestamp_ns)) + " s)");
  }
  for (const SequenceImageWithGroundtruth& image : images) {
    if (image.world_from_cam_groundtruth) {
      add_frame(image, *image.world_from_cam_groundtruth);
    } else if (association.skip_images_without_pose) {
      ++sequence->num_images_without_pose;
    } else {
      ThrowInputError(image.image.path, 0, "",
                      "the ground truth in " + groundtruth_file +
                          " does not cover the image's timestamp");
    }
  }
}

}  // namespace importer
}  // namespace dpba
