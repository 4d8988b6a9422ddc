#include "import/stereo_depth.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "common/util/options.h"

namespace dpba {
namespace importer {
namespace {

// SGBM stores disparities in 1/16 px.
constexpr double kSgbmScale = 1.0 / 16.0;
// Rows of a rectified horizontal rig differ by at most this, relative to the
// baseline term of P2.
constexpr double kMaxVerticalOffset = 1e-6;

cv::Matx33d CameraMatrix(const Camera& camera) {
  const auto& k = camera.intrinsics();
  return cv::Matx33d(k[0], 0.0, k[2], 0.0, k[1], k[3], 0.0, 0.0, 1.0);
}

// OpenCV's k1 k2 p1 p2 (k3) for radtan, zeros for pinhole.
cv::Mat DistortionCoefficients(const Camera& camera) {
  if (camera.model() != CameraModel::kRadTan &&
      camera.model() != CameraModel::kPinhole) {
    throw std::invalid_argument("stereo depth needs radtan or pinhole cameras");
  }
  const int count = std::max(4, static_cast<int>(camera.distortion().size()));
  cv::Mat coefficients = cv::Mat::zeros(1, count, CV_64F);
  for (size_t i = 0; i < camera.distortion().size(); ++i) {
    coefficients.at<double>(0, static_cast<int>(i)) = camera.distortion()[i];
  }
  return coefficients;
}

}  // namespace

bool StereoDepthOptions::Check(std::string* why) const {
  return CheckField(num_disparities > 0 && num_disparities % 16 == 0,
                    "num_disparities", "a positive multiple of 16",
                    num_disparities, why) &&
         CheckField(block_size >= 1 && block_size % 2 == 1, "block_size",
                    "odd, >= 1", block_size, why) &&
         CheckField(uniqueness_ratio >= 0, "uniqueness_ratio", ">= 0",
                    uniqueness_ratio, why) &&
         CheckField(speckle_window_size >= 0, "speckle_window_size", ">= 0",
                    speckle_window_size, why) &&
         CheckField(speckle_range >= 1, "speckle_range", ">= 1", speckle_range,
                    why) &&
         CheckField(max_left_right_difference >= 0.0,
                    "max_left_right_difference", ">= 0",
                    max_left_right_difference, why) &&
         CheckField(min_disparity > 0.0, "min_disparity", "> 0", min_disparity,
                    why) &&
         CheckField(rectify_alpha >= 0.0 && rectify_alpha <= 1.0,
                    "rectify_alpha", "in [0, 1]", rectify_alpha, why);
}

StereoRig::StereoRig(const Camera& left, const Camera& right,
                     const SE3& right_from_left,
                     const StereoDepthOptions& options)
    : left_(left), options_(options) {
  if (left.width() != right.width() || left.height() != right.height()) {
    throw std::invalid_argument("the stereo cameras differ in image size");
  }
  const cv::Size size(left.width(), left.height());
  const Mat3 rotation = right_from_left.RotationMatrix();
  cv::Matx33d r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r(i, j) = rotation(i, j);
  }
  const cv::Vec3d t(right_from_left.translation.x(),
                    right_from_left.translation.y(),
                    right_from_left.translation.z());
  const cv::Matx33d k_left = CameraMatrix(left);
  const cv::Matx33d k_right = CameraMatrix(right);
  const cv::Mat d_left = DistortionCoefficients(left);
  const cv::Mat d_right = DistortionCoefficients(right);
  cv::Matx34d p_left, p_right;
  cv::Mat q;
  cv::stereoRectify(k_left, d_left, k_right, d_right, size, r, t,
                    rect_from_left_, rect_from_right_, p_left, p_right, q,
                    cv::CALIB_ZERO_DISPARITY, options.rectify_alpha, size);
  focal_ = p_left(0, 0);
  cx_ = p_left(0, 2);
  cy_ = p_left(1, 2);
  // P2 = [f 0 cx -f B; 0 f cy 0; 0 0 1 0] for a horizontal rig.
  baseline_ = -p_right(0, 3) / p_right(0, 0);
  if (!(baseline_ > 0.0) ||
      std::abs(p_right(1, 3)) > kMaxVerticalOffset * std::abs(p_right(0, 3))) {
    throw std::invalid_argument(
        "the stereo rig is not horizontal with the right camera on the right");
  }
  cv::initUndistortRectifyMap(k_left, d_left, rect_from_left_, p_left, size,
                              CV_32FC1, left_map_x_, left_map_y_);
  cv::initUndistortRectifyMap(k_right, d_right, rect_from_right_, p_right, size,
                              CV_32FC1, right_map_x_, right_map_y_);
}

cv::Mat StereoRig::ComputeDisparity(const cv::Mat& left,
                                    const cv::Mat& right) const {
  CV_Assert(left.type() == CV_8UC1 && right.type() == CV_8UC1);
  CV_Assert(left.cols == left_.width() && left.rows == left_.height());
  CV_Assert(right.size() == left.size());
  cv::Mat left_rect, right_rect;
  cv::remap(left, left_rect, left_map_x_, left_map_y_, cv::INTER_LINEAR);
  cv::remap(right, right_rect, right_map_x_, right_map_y_, cv::INTER_LINEAR);

  const int block = options_.block_size;
  // P1, P2: OpenCV's suggested smoothness penalties for one channel.
  const cv::Ptr<cv::StereoSGBM> sgbm = cv::StereoSGBM::create(
      0, options_.num_disparities, block, 8 * block * block, 32 * block * block,
      /*disp12MaxDiff=*/-1, /*preFilterCap=*/63, options_.uniqueness_ratio,
      options_.speckle_window_size, options_.speckle_range,
      cv::StereoSGBM::MODE_SGBM);
  cv::Mat left_to_right;
  sgbm->compute(left_rect, right_rect, left_to_right);
  // Right-to-left: the mirrored pair, right image first, mirrored back.
  cv::Mat left_flipped, right_flipped, right_to_left;
  cv::flip(left_rect, left_flipped, 1);
  cv::flip(right_rect, right_flipped, 1);
  sgbm->compute(right_flipped, left_flipped, right_to_left);
  cv::flip(right_to_left, right_to_left, 1);

  cv::Mat disparity(left.size(), CV_32F, cv::Scalar(0.0f));
  for (int y = 0; y < disparity.rows; ++y) {
    const int16_t* lr = left_to_right.ptr<int16_t>(y);
    const int16_t* rl = right_to_left.ptr<int16_t>(y);
    float* out = disparity.ptr<float>(y);
    for (int x = 0; x < disparity.cols; ++x) {
      const double d = kSgbmScale * lr[x];
      if (d < options_.min_disparity) continue;
      const int x_right = static_cast<int>(std::lround(x - d));
      if (x_right < 0) continue;
      const double d_back = kSgbmScale * rl[x_right];
      if (d_back <= 0.0 ||
          std::abs(d - d_back) > options_.max_left_right_difference) {
        continue;
      }
      out[x] = static_cast<float>(d);
    }
  }
  return disparity;
}

std::optional<Vec3> StereoRig::PointAt(const cv::Mat& disparity,
                                       const Vec2& uv_left) const {
  Vec3 bearing;
  if (!left_.Unproject(uv_left, &bearing)) return std::nullopt;
  // The bearing in the rectified left frame and its rectified pixel (what
  // cv::undistortPoints with R1, P1 computes, here with the camera's exact
  // unprojection).
  const cv::Vec3d b(bearing.x(), bearing.y(), bearing.z());
  const cv::Vec3d b_rect = rect_from_left_ * b;
  if (b_rect[2] <= 0.0) return std::nullopt;
  const long x = std::lround(focal_ * b_rect[0] / b_rect[2] + cx_);
  const long y = std::lround(focal_ * b_rect[1] / b_rect[2] + cy_);
  if (x < 0 || y < 0 || x >= disparity.cols || y >= disparity.rows) {
    return std::nullopt;
  }
  const float d = disparity.at<float>(static_cast<int>(y), static_cast<int>(x));
  if (d <= 0.0f) return std::nullopt;
  // Z_rect = f B / d; the point is Z_rect / b_rect.z along the bearing
  // (R1^T rotates it back into the left camera).
  const double z_rect = focal_ * baseline_ / d;
  return Vec3(bearing * (z_rect / b_rect[2]));
}

}  // namespace importer
}  // namespace dpba
