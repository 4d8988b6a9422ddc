// Templated camera projection; included by camera.h only.
#pragma once

#include <cmath>

namespace dpba {

template <typename T>
bool Camera::Project(const T* point_cam, T* uv) const {
  using std::atan2;
  using std::sqrt;
  const double fx = intrinsics_[0];
  const double fy = intrinsics_[1];
  const double cx = intrinsics_[2];
  const double cy = intrinsics_[3];
  const T& x = point_cam[0];
  const T& y = point_cam[1];
  const T& z = point_cam[2];

  switch (model_) {
    case CameraModel::kPinhole: {
      if (!(z > kMinDepth)) return false;
      uv[0] = fx * (x / z) + cx;
      uv[1] = fy * (y / z) + cy;
      return true;
    }
    case CameraModel::kRadTan: {
      if (!(z > kMinDepth)) return false;
      const double k1 = distortion_[0];
      const double k2 = distortion_[1];
      const double p1 = distortion_[2];
      const double p2 = distortion_[3];
      const T xn = x / z;
      const T yn = y / z;
      const T xx = xn * xn;
      const T yy = yn * yn;
      const T xy = xn * yn;
      const T r2 = xx + yy;
      if (!(r2 < max_radius2_)) return false;
      T radial = 1.0 + r2 * (k1 + k2 * r2);
      // + k3 r^6 with 5 coefficients (4 skip its Jet products).
      if (distortion_.size() == 5) radial += distortion_[4] * r2 * r2 * r2;
      const T xd = xn * radial + 2.0 * p1 * xy + p2 * (r2 + 2.0 * xx);
      const T yd = yn * radial + p1 * (r2 + 2.0 * yy) + 2.0 * p2 * xy;
      uv[0] = fx * xd + cx;
      uv[1] = fy * yd + cy;
      return true;
    }
    case CameraModel::kKannalaBrandt: {
      const double k1 = distortion_[0];
      const double k2 = distortion_[1];
      const double k3 = distortion_[2];
      const double k4 = distortion_[3];
      const T r2 = x * x + y * y;
      if (!(r2 + z * z > kMinDepth * kMinDepth)) return false;
      // g = theta_d / r, so that the pixel offset is f g (x, y).
      T g;
      if (z > 0.0 && r2 < kFisheyeSeriesRadius2 * z * z) {
        // Near the optical axis: theta / r = 1/z - r^2 / (3 z^3) + O(r^4), so
        // g = 1/z + (k1 - 1/3) r^2 / z^3. Avoids sqrt at r = 0 for Jets.
        g = (1.0 + (k1 - 1.0 / 3.0) * r2 / (z * z)) / z;
      } else {
        const T r = sqrt(r2);
        const T theta = atan2(r, z);
        if (!(theta < max_theta_)) return false;
        const T theta2 = theta * theta;
        const T theta_d =
            theta *
            (1.0 + theta2 * (k1 + theta2 * (k2 + theta2 * (k3 + theta2 * k4))));
        g = theta_d / r;
      }
      uv[0] = fx * (g * x) + cx;
      uv[1] = fy * (g * y) + cy;
      return true;
    }
  }
  return false;
}

}  // namespace dpba
