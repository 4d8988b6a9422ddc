// Camera models with fixed intrinsics: pinhole, radtan (OpenCV/EuRoC
// radial-tangential k1 k2 p1 p2, optionally k3: OpenCV's plumb bob) and
// kannala_brandt (4-coefficient equidistant fisheye, OpenCV fisheye). Pixel
// origin at the centre of the top-left pixel, u right, v down
// (docs/map_format.md).
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace dpba {

enum class CameraModel { kPinhole, kRadTan, kKannalaBrandt };

// "pinhole" | "radtan" | "kannala_brandt"; FromString is false on unknown.
std::string ToString(CameraModel model);
bool FromString(const std::string& name, CameraModel* model);
// "" when `count` distortion coefficients fit the model (pinhole 0, radtan 4
// or 5, kannala_brandt 4), otherwise the error "camera model radtan takes 4
// or 5 distortion coefficients, got 6".
std::string DistortionCountMismatch(CameraModel model, size_t count);

class Camera {
 public:
  Camera() = default;
  // intrinsics = fx, fy, cx, cy; distortion = pinhole: none; radtan: k1 k2
  // p1 p2 or k1 k2 p1 p2 k3; kannala_brandt: k1 k2 k3 k4. Throws
  // std::invalid_argument on a wrong count (DistortionCountMismatch) or a
  // non-positive size or focal length.
  Camera(CameraModel model, int width, int height,
         const std::array<double, 4>& intrinsics,
         const std::vector<double>& distortion);

  CameraModel model() const { return model_; }
  int width() const { return width_; }
  int height() const { return height_; }
  const std::array<double, 4>& intrinsics() const { return intrinsics_; }
  const std::vector<double>& distortion() const { return distortion_; }

  // Projects a point in camera coordinates to a pixel. Returns false when the
  // point is behind the camera or outside the model's valid domain. Templated
  // so that Ceres autodiff can use it (T = double or ceres::Jet).
  //
  // Valid domain: pinhole and radtan need z > kMinDepth; radtan also needs the
  // normalised radius (x/z, y/z) inside the region where the radial
  // distortion r (1 + k1 r^2 + k2 r^4 + k3 r^6) is increasing (k3 = 0 with
  // 4 coefficients), so that far-off points cannot fold back into the image.
  // kannala_brandt accepts any direction (also z <= 0) with the angle to the
  // optical axis theta < max_theta(): the first zero of d(theta_d)/d(theta),
  // capped at kMaxFisheyeTheta.
  template <typename T>
  bool Project(const T* point_cam, T* uv) const;

  // As above, with the 2x3 Jacobian d(uv)/d(point_cam) when J is non-null.
  bool Project(const Eigen::Vector3d& point_cam, Eigen::Vector2d* uv,
               Eigen::Matrix<double, 2, 3>* J_uv_point = nullptr) const;

  // Unit bearing (in camera coordinates) of a pixel. radtan and
  // kannala_brandt invert the distortion iteratively. Returns false when the
  // iteration does not converge.
  bool Unproject(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing) const;

  // The camera of the images at 1/2^level of the resolution
  // (Image::HalfResolution applied `level` times): size and focal lengths
  // halved per level, the principal point mapped as pixel centres are,
  // c_l = (c + 0.5) / 2^level - 0.5; the distortion, in normalised
  // coordinates or angles, is the same. Throws std::invalid_argument when
  // level < 0 or the image would have no pixel.
  Camera AtLevel(int level) const;
  // A pixel of this camera in the camera AtLevel(level).
  static Eigen::Vector2d PixelAtLevel(const Eigen::Vector2d& uv, int level);

  // True when margin <= u <= width-1-margin and likewise for v.
  bool IsInImage(const Eigen::Vector2d& uv, double margin) const;
  // "" when an image of width x height fits this camera, otherwise the
  // error "image 'NAME' is WxH, the camera is WxH".
  std::string ImageSizeMismatch(const std::string& name, int width,
                                int height) const;

  // Smallest accepted z for pinhole and radtan, and smallest accepted
  // distance from the camera centre for kannala_brandt.
  static constexpr double kMinDepth = 1e-6;
  // Cap on the kannala_brandt angle to the optical axis (135 degrees, wider
  // than any fisheye lens; keeps away from the singular direction straight
  // behind the camera).
  static constexpr double kMaxFisheyeTheta = 0.75 * 3.14159265358979323846;
  // kannala_brandt uses a series in r^2 / z^2 below this value (its dropped
  // terms are below 1e-16 relative).
  static constexpr double kFisheyeSeriesRadius2 = 1e-8;

  // Upper bound (exclusive) of the kannala_brandt angle theta, in radians.
  double max_theta() const { return max_theta_; }
  // Upper bound (exclusive) of the squared normalised radius for radtan;
  // infinity when the radial distortion is increasing everywhere.
  double max_radius2() const { return max_radius2_; }

 private:
  CameraModel model_ = CameraModel::kPinhole;
  int width_ = 0;
  int height_ = 0;
  std::array<double, 4> intrinsics_{};
  std::vector<double> distortion_;
  double max_theta_ = kMaxFisheyeTheta;
  double max_radius2_ = std::numeric_limits<double>::infinity();
};

}  // namespace dpba

#include "common/geometry/camera_impl.h"
