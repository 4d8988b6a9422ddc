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
  if (poses_path.empty() || PathExists(groundtruth_file)) {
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
