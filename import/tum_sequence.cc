#include "import/tum_sequence.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "common/map/trajectory.h"
#include "common/util/error.h"
#include "common/util/file_util.h"
#include "common/util/options.h"
#include "import/keyframe_depth.h"

namespace dpba {
namespace importer {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kImageListColumns = {"timestamp", "filename"};

// Seconds whose nanoseconds fit an int64_t.
constexpr double kMaxSeconds = 9.2e9;

double Seconds(int64_t timestamp_ns) { return 1e-9 * timestamp_ns; }

// For each image of `rgb`, the index of its depth image in `depth`, or -1:
// as associate.py of the TUM RGB-D benchmark, every pair with
// |t_rgb - (t_depth + offset)| < max_difference, the nearest first (ties by
// the stamps), taken unless one of its stamps is in a pair already. Both
// lists are sorted by stamp.
std::vector<int64_t> AssociateDepth(const std::vector<ListedImage>& rgb,
                                    const std::vector<ListedImage>& depth,
                                    double offset, double max_difference) {
  std::vector<std::tuple<double, size_t, size_t>> candidates;
  for (size_t i = 0; i < rgb.size(); ++i) {
    const double t = rgb[i].timestamp;
    auto it = std::lower_bound(depth.begin(), depth.end(), t - max_difference,
                               [offset](const ListedImage& d, double value) {
                                 return d.timestamp + offset < value;
                               });
    for (; it != depth.end() && it->timestamp + offset < t + max_difference;
         ++it) {
      const double difference = std::abs(t - (it->timestamp + offset));
      if (difference < max_difference) {
        candidates.emplace_back(difference, i, it - depth.begin());
      }
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::vector<int64_t> depth_of_rgb(rgb.size(), -1);
  std::vector<bool> depth_used(depth.size(), false);
  for (const auto& [difference, i, j] : candidates) {
    if (depth_of_rgb[i] >= 0 || depth_used[j]) continue;
    depth_of_rgb[i] = j;
    depth_used[j] = true;
  }
  return depth_of_rgb;
}

}  // namespace

bool TumSequenceOptions::Check(std::string* why) const {
  return CheckField(max_depth_time_difference > 0.0,
                    "max_depth_time_difference", "> 0",
                    max_depth_time_difference, why) &&
         CheckField(std::isfinite(depth_time_offset), "depth_time_offset",
                    "finite", depth_time_offset, why) &&
         CheckDepthScale(depth_scale, why) &&
         CheckField(max_groundtruth_gap > 0.0, "max_groundtruth_gap", "> 0",
                    max_groundtruth_gap, why);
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
    if (!fs::is_regular_file(listed.image.path)) {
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

Sequence ReadTumSequence(const std::string& folder, const Camera& camera,
                         const std::string& poses_path,
                         const TumSequenceOptions& options,
                         const AssociationOptions& association) {
  std::string why;
  if (!options.Check(&why)) {
    throw std::invalid_argument("TumSequenceOptions: " + why);
  }
  if (!association.Check(&why)) {
    throw std::invalid_argument("AssociationOptions: " + why);
  }
  const fs::path root(folder);
  const std::string rgb_list = (root / "rgb.txt").string();
  const std::string depth_list = (root / "depth.txt").string();
  const std::string groundtruth_file = (root / "groundtruth.txt").string();
  const std::vector<ListedImage> rgb =
      ReadImageList(rgb_list, ' ', StampUnit::kSeconds, folder);
  const std::vector<ListedImage> depth =
      ReadImageList(depth_list, ' ', StampUnit::kSeconds, folder);
  const std::vector<int64_t> depth_of_rgb = AssociateDepth(
      rgb, depth, options.depth_time_offset, options.max_depth_time_difference);

  std::vector<TimedPose> groundtruth;
  if (poses_path.empty() || fs::exists(groundtruth_file)) {
    groundtruth = ReadTum(groundtruth_file);
    std::stable_sort(groundtruth.begin(), groundtruth.end(),
                     [](const TimedPose& a, const TimedPose& b) {
                       return a.timestamp < b.timestamp;
                     });
  }

  Sequence sequence;
  sequence.camera = camera;
  sequence.depth_source = DepthSource::kDepthImages;
  sequence.depth_scale = options.depth_scale;
  std::vector<SequenceImageWithGroundtruth> images;
  for (size_t i = 0; i < rgb.size(); ++i) {
    if (depth_of_rgb[i] < 0) {
      ++sequence.num_images_without_depth;
      continue;
    }
    images.push_back({rgb[i].image, depth[depth_of_rgb[i]].image.path,
                      InterpolatePose(groundtruth, rgb[i].timestamp,
                                      options.max_groundtruth_gap)});
  }
  if (images.empty()) {
    ThrowInputError(depth_list, 0, "",
                    "pairs no image of " + rgb_list +
                        ": no depth stamp within " +
                        FormatDouble(options.max_depth_time_difference) +
                        " s of an image's");
  }
  SetStartingPoses(images, poses_path, groundtruth_file, association,
                   &sequence);
  return sequence;
}

}  // namespace importer
}  // namespace dpba
