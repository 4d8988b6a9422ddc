#include "common/camera.h"

#include <cmath>
#include <stdexcept>

namespace dpba {

std::string ToString(CameraModel model) {
  switch (model) {
    case CameraModel::kPinhole:
      return "pinhole";
    case CameraModel::kRadTan:
      return "radtan";
    case CameraModel::kKannalaBrandt:
      return "kannala_brandt";
  }
  return "unknown";
}

bool FromString(const std::string& name, CameraModel* model) {
  for (CameraModel m : {CameraModel::kPinhole, CameraModel::kRadTan,
                        CameraModel::kKannalaBrandt}) {
    if (name == ToString(m)) {
      *model = m;
      return true;
    }
  }
  return false;
}

int NumDistortionCoeffs(CameraModel model) {
  return model == CameraModel::kPinhole ? 0 : 4;
}

Camera::Camera(CameraModel model, int width, int height,
               const std::array<double, 4>& intrinsics,
               const std::vector<double>& distortion)
    : model_(model),
      width_(width),
      height_(height),
      intrinsics_(intrinsics),
      distortion_(distortion) {
  if (width <= 0 || height <= 0) {
    throw std::invalid_argument("camera width and height must be positive");
  }
  if (!(intrinsics[0] > 0.0) || !(intrinsics[1] > 0.0)) {
    throw std::invalid_argument("camera focal lengths must be positive");
  }
  for (double x : intrinsics) {
    if (!std::isfinite(x)) throw std::invalid_argument("intrinsics must be finite");
  }
  for (double x : distortion) {
    if (!std::isfinite(x)) throw std::invalid_argument("distortion must be finite");
  }
  if (static_cast<int>(distortion.size()) != NumDistortionCoeffs(model)) {
    throw std::invalid_argument(
        "camera model " + ToString(model) + " takes " +
        std::to_string(NumDistortionCoeffs(model)) +
        " distortion coefficients, got " + std::to_string(distortion.size()));
  }
}

bool Camera::IsInImage(const Eigen::Vector2d& uv, double margin) const {
  return uv.x() >= margin && uv.y() >= margin &&
         uv.x() <= width_ - 1 - margin && uv.y() <= height_ - 1 - margin;
}

}  // namespace dpba
