#include "import/keyframe_depth.h"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "common/util/options.h"

namespace dpba {
namespace importer {

std::optional<double> KeyframeDepth::InverseDistanceAt(const Vec2& uv) const {
  const std::optional<Vec3> point = PointAt(uv);
  if (!point) return std::nullopt;
  return 1.0 / point->norm();
}

bool CheckDepthScale(double depth_scale, std::string* why) {
  return CheckField(std::isfinite(depth_scale) && depth_scale > 0.0,
                    "depth_scale", "finite and > 0", depth_scale, why);
}

DepthImage::DepthImage(const Camera& camera, cv::Mat depth, double depth_scale)
    : camera_(camera), depth_(std::move(depth)), depth_scale_(depth_scale) {
  if (depth_.type() != CV_16UC1 || depth_.cols != camera.width() ||
      depth_.rows != camera.height()) {
    throw std::invalid_argument(
        "a depth image must be 16-bit single channel of the camera's size");
  }
  std::string why;
  if (!CheckDepthScale(depth_scale, &why)) throw std::invalid_argument(why);
}

std::optional<Vec3> DepthImage::PointAt(const Vec2& uv) const {
  const long x = std::lround(uv.x());
  const long y = std::lround(uv.y());
  if (x < 0 || y < 0 || x >= depth_.cols || y >= depth_.rows) {
    return std::nullopt;
  }
  const double z =
      depth_.at<uint16_t>(static_cast<int>(y), static_cast<int>(x)) /
      depth_scale_;
  if (!std::isfinite(z) || z <= 0.0) return std::nullopt;
  Vec3 bearing;
  if (!camera_.Unproject(uv, &bearing) || bearing.z() <= 0.0) {
    return std::nullopt;
  }
  return Vec3(bearing * (z / bearing.z()));
}

KeyframePoints SelectPointsWithDepth(const cv::Mat& image,
                                     const KeyframeDepth& depth,
                                     const PointSelectionOptions& options,
                                     uint64_t random_seed) {
  const std::vector<Eigen::Vector2i> pixels =
      SelectPoints(image, cv::Mat(), options, random_seed);
  KeyframePoints result;
  result.num_selected = static_cast<int>(pixels.size());
  for (const Eigen::Vector2i& pixel : pixels) {
    const Vec2 uv = pixel.cast<double>();
    if (const std::optional<double> inv_dist = depth.InverseDistanceAt(uv)) {
      result.points.push_back({uv, *inv_dist});
    }
  }
  return result;
}

}  // namespace importer
}  // namespace dpba
