#include "common/geometry/camera.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "common/util/enum_names.h"

namespace dpba {
namespace {

// Unproject iterates until the reprojection error is below this, in pixels.
constexpr double kUnprojectTolerancePx = 1e-10;
constexpr int kMaxUnprojectIterations = 100;
// Samples of d(theta_d)/d(theta) when searching its first zero.
constexpr int kFisheyeDomainSamples = 2000;

// theta_d(theta) of kannala_brandt and its derivative.
void FisheyeThetaD(const std::vector<double>& k, double theta, double* theta_d,
                   double* dtheta_d) {
  const double t2 = theta * theta;
  *theta_d =
      theta * (1.0 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))));
  *dtheta_d =
      1.0 + t2 * (3.0 * k[0] +
                  t2 * (5.0 * k[1] + t2 * (7.0 * k[2] + t2 * 9.0 * k[3])));
}

// Bisects [lo, hi], given f(lo) > 0 and not f(hi) > 0, down to adjacent
// doubles; returns the end where f is still positive.
template <typename F>
double BisectToLastPositive(const F& f, double lo, double hi) {
  for (;;) {
    const double mid = 0.5 * (lo + hi);
    if (!(mid > lo && mid < hi)) return lo;
    (f(mid) > 0.0 ? lo : hi) = mid;
  }
}

// First theta in (0, kMaxFisheyeTheta) where d(theta_d)/d(theta) reaches 0,
// or kMaxFisheyeTheta when it stays positive.
double FisheyeMaxTheta(const std::vector<double>& k) {
  const auto dtheta_d = [&k](double theta) {
    double theta_d, derivative;
    FisheyeThetaD(k, theta, &theta_d, &derivative);
    return derivative;
  };
  double lo = 0.0;
  for (int i = 1; i <= kFisheyeDomainSamples; ++i) {
    const double hi = Camera::kMaxFisheyeTheta * i / kFisheyeDomainSamples;
    if (dtheta_d(hi) <= 0.0) return BisectToLastPositive(dtheta_d, lo, hi);
    lo = hi;
  }
  return Camera::kMaxFisheyeTheta;
}

// The positive roots of a s^2 + b s + c in increasing order, infinity for
// each one missing.
std::array<double, 2> PositiveQuadraticRoots(double a, double b, double c) {
  const double inf = std::numeric_limits<double>::infinity();
  if (a == 0.0) {
    const double s = b != 0.0 ? -c / b : -1.0;
    return {s > 0.0 ? s : inf, inf};
  }
  const double disc = b * b - 4.0 * a * c;
  if (disc < 0.0) return {inf, inf};
  // Stable form: the roots are q / a and c / q.
  const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
  std::array<double, 2> roots = {inf, inf};
  for (double s : {q / a, c / q}) {
    if (!(s > 0.0)) continue;
    if (s < roots[0]) {
      roots[1] = roots[0];
      roots[0] = s;
    } else if (s < roots[1]) {
      roots[1] = s;
    }
  }
  return roots;
}

// Smallest s = r^2 > 0 where d/dr [r (1 + k1 r^2 + k2 r^4 + k3 r^6)] =
// 1 + 3 k1 s + 5 k2 s^2 + 7 k3 s^3 reaches 0, or infinity.
double RadTanMaxRadius2(double k1, double k2, double k3) {
  if (k3 == 0.0) return PositiveQuadraticRoots(5.0 * k2, 3.0 * k1, 1.0)[0];
  const auto slope = [=](double s) {
    return 1.0 + s * (3.0 * k1 + s * (5.0 * k2 + s * 7.0 * k3));
  };
  // The slope is 1 at s = 0, monotone between its stationary points, and
  // has its roots below Cauchy's bound: its first zero lies in the first of
  // these intervals whose end is not positive.
  const std::array<double, 2> stationary =
      PositiveQuadraticRoots(21.0 * k3, 10.0 * k2, 3.0 * k1);
  const double root_bound =
      1.0 + std::max({1.0, std::abs(3.0 * k1), std::abs(5.0 * k2)}) /
                std::abs(7.0 * k3);
  double lo = 0.0;
  for (double end : {stationary[0], stationary[1], root_bound}) {
    const double hi = std::min(end, root_bound);
    if (!(slope(hi) > 0.0)) return BisectToLastPositive(slope, lo, hi);
    lo = hi;
  }
  return std::numeric_limits<double>::infinity();
}

// Distorted normalised coordinates of radtan (with k3 when k has 5
// coefficients) and their 2x2 Jacobian [a b; b d] with respect to (xn, yn)
// (it is symmetric).
void RadTanDistort(const std::vector<double>& k, double xn, double yn,
                   double* xd, double* yd, double* a, double* b, double* d) {
  const double k1 = k[0];
  const double k2 = k[1];
  const double p1 = k[2];
  const double p2 = k[3];
  const double xx = xn * xn;
  const double yy = yn * yn;
  const double xy = xn * yn;
  const double r2 = xx + yy;
  double radial = 1.0 + r2 * (k1 + k2 * r2);
  // d(radial)/d(xn) = c xn, likewise for yn.
  double c = 2.0 * (k1 + 2.0 * k2 * r2);
  if (k.size() == 5) {  // + k3 r^6, in the templated Project's order
    const double k3_r4 = k[4] * r2 * r2;
    radial += k3_r4 * r2;
    c += 6.0 * k3_r4;
  }
  *xd = xn * radial + 2.0 * p1 * xy + p2 * (r2 + 2.0 * xx);
  *yd = yn * radial + p1 * (r2 + 2.0 * yy) + 2.0 * p2 * xy;
  *a = radial + c * xx + 2.0 * p1 * yn + 6.0 * p2 * xn;
  *b = c * xy + 2.0 * p1 * xn + 2.0 * p2 * yn;
  *d = radial + c * yy + 6.0 * p1 * yn + 2.0 * p2 * xn;
}

}  // namespace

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
  return EnumFromName(name,
                      {CameraModel::kPinhole, CameraModel::kRadTan,
                       CameraModel::kKannalaBrandt},
                      model);
}

std::string DistortionCountMismatch(CameraModel model, size_t count) {
  // The accepted counts are min_count..max_count.
  size_t min_count = 4;
  size_t max_count = 4;
  switch (model) {
    case CameraModel::kPinhole:
      min_count = max_count = 0;
      break;
    case CameraModel::kRadTan:
      max_count = 5;
      break;
    case CameraModel::kKannalaBrandt:
      break;
  }
  if (count >= min_count && count <= max_count) return "";
  return "camera model " + ToString(model) + " takes " +
         std::to_string(min_count) +
         (max_count > min_count ? " or " + std::to_string(max_count) : "") +
         " distortion coefficients, got " + std::to_string(count);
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
    if (!std::isfinite(x))
      throw std::invalid_argument("intrinsics must be finite");
  }
  for (double x : distortion) {
    if (!std::isfinite(x))
      throw std::invalid_argument("distortion must be finite");
  }
  const std::string count_mismatch =
      DistortionCountMismatch(model, distortion.size());
  if (!count_mismatch.empty()) throw std::invalid_argument(count_mismatch);
  if (model == CameraModel::kRadTan) {
    max_radius2_ =
        RadTanMaxRadius2(distortion[0], distortion[1],
                         distortion.size() == 5 ? distortion[4] : 0.0);
  } else if (model == CameraModel::kKannalaBrandt) {
    max_theta_ = FisheyeMaxTheta(distortion);
  }
}

bool Camera::Project(const Eigen::Vector3d& point_cam, Eigen::Vector2d* uv,
                     Eigen::Matrix<double, 2, 3>* J_uv_point) const {
  if (J_uv_point == nullptr) return Project(point_cam.data(), uv->data());
  const double fx = intrinsics_[0];
  const double fy = intrinsics_[1];
  const double cx = intrinsics_[2];
  const double cy = intrinsics_[3];
  const double x = point_cam.x();
  const double y = point_cam.y();
  const double z = point_cam.z();
  Eigen::Matrix<double, 2, 3>& J = *J_uv_point;

  switch (model_) {
    case CameraModel::kPinhole: {
      if (!(z > kMinDepth)) return false;
      const double z_inv = 1.0 / z;
      const double xn = x * z_inv;
      const double yn = y * z_inv;
      *uv << fx * xn + cx, fy * yn + cy;
      J << fx * z_inv, 0.0, -fx * xn * z_inv,  //
          0.0, fy * z_inv, -fy * yn * z_inv;
      return true;
    }
    case CameraModel::kRadTan: {
      if (!(z > kMinDepth)) return false;
      const double z_inv = 1.0 / z;
      const double xn = x * z_inv;
      const double yn = y * z_inv;
      if (!(xn * xn + yn * yn < max_radius2_)) return false;
      double xd, yd, a, b, d;
      RadTanDistort(distortion_, xn, yn, &xd, &yd, &a, &b, &d);
      *uv << fx * xd + cx, fy * yd + cy;
      // J = diag(f) [a b; b d] d(xn, yn)/d(x, y, z).
      const double fx_z = fx * z_inv;
      const double fy_z = fy * z_inv;
      J << fx_z * a, fx_z * b, -fx_z * (a * xn + b * yn),  //
          fy_z * b, fy_z * d, -fy_z * (b * xn + d * yn);
      return true;
    }
    case CameraModel::kKannalaBrandt: {
      const double r2 = x * x + y * y;
      const double z2 = z * z;
      if (!(r2 + z2 > kMinDepth * kMinDepth)) return false;
      // uv = f g (x, y) + c with g = theta_d / r; dg/dx = h x, dg/dy = h y.
      double g, h, g_z;
      if (z > 0.0 && r2 < kFisheyeSeriesRadius2 * z2) {
        // Series of the templated version: g = (1 + c r^2 / z^2) / z.
        const double c = distortion_[0] - 1.0 / 3.0;
        const double z_inv = 1.0 / z;
        const double z_inv2 = z_inv * z_inv;
        g = (1.0 + c * r2 * z_inv2) * z_inv;
        h = 2.0 * c * z_inv2 * z_inv;
        g_z = -z_inv2 * (1.0 + 3.0 * c * r2 * z_inv2);
      } else {
        const double r = std::sqrt(r2);
        const double theta = std::atan2(r, z);
        if (!(theta < max_theta_)) return false;
        double theta_d, dtheta_d;
        FisheyeThetaD(distortion_, theta, &theta_d, &dtheta_d);
        const double rho2_inv = 1.0 / (r2 + z2);
        g = theta_d / r;
        h = (dtheta_d * z * rho2_inv - g) / r2;
        g_z = -dtheta_d * rho2_inv;
      }
      *uv << fx * g * x + cx, fy * g * y + cy;
      const double hxy = h * x * y;
      J << fx * (g + h * x * x), fx * hxy, fx * g_z * x,  //
          fy * hxy, fy * (g + h * y * y), fy * g_z * y;
      return true;
    }
  }
  return false;
}

bool Camera::Unproject(const Eigen::Vector2d& uv,
                       Eigen::Vector3d* bearing) const {
  if (!uv.allFinite()) return false;
  const double fx = intrinsics_[0];
  const double fy = intrinsics_[1];
  const double mx = (uv.x() - intrinsics_[2]) / fx;
  const double my = (uv.y() - intrinsics_[3]) / fy;

  switch (model_) {
    case CameraModel::kPinhole: {
      *bearing = Eigen::Vector3d(mx, my, 1.0).normalized();
      return true;
    }
    case CameraModel::kRadTan: {
      // Newton (Gauss-Newton on a square system) on distort(xn, yn) = m,
      // starting from the distorted point.
      double xn = mx;
      double yn = my;
      for (int i = 0; i < kMaxUnprojectIterations; ++i) {
        double xd, yd, a, b, d;
        RadTanDistort(distortion_, xn, yn, &xd, &yd, &a, &b, &d);
        const double ex = xd - mx;
        const double ey = yd - my;
        if (std::hypot(fx * ex, fy * ey) < kUnprojectTolerancePx) {
          if (!(xn * xn + yn * yn < max_radius2_)) return false;
          *bearing = Eigen::Vector3d(xn, yn, 1.0).normalized();
          return true;
        }
        const double det = a * d - b * b;
        if (!(std::abs(det) > 1e-12)) return false;
        xn -= (d * ex - b * ey) / det;
        yn -= (a * ey - b * ex) / det;
        if (!std::isfinite(xn) || !std::isfinite(yn)) return false;
      }
      return false;
    }
    case CameraModel::kKannalaBrandt: {
      const double target = std::hypot(mx, my);
      const double f_max = std::max(fx, fy);
      if (f_max * target < kUnprojectTolerancePx) {
        *bearing = Eigen::Vector3d(mx, my, 1.0).normalized();
        return true;
      }
      // Newton on theta_d(theta) = target, safeguarded by bisection on the
      // bracket [0, max_theta_] where theta_d is increasing.
      double theta_d, dtheta_d;
      FisheyeThetaD(distortion_, max_theta_, &theta_d, &dtheta_d);
      if (!(target < theta_d)) return false;
      double lo = 0.0;
      double hi = max_theta_;
      double theta = target < max_theta_ ? target : 0.5 * max_theta_;
      for (int i = 0; i < kMaxUnprojectIterations; ++i) {
        FisheyeThetaD(distortion_, theta, &theta_d, &dtheta_d);
        const double e = theta_d - target;
        if (f_max * std::abs(e) < kUnprojectTolerancePx) {
          const double s = std::sin(theta) / target;
          *bearing = Eigen::Vector3d(s * mx, s * my, std::cos(theta));
          return true;
        }
        (e > 0.0 ? hi : lo) = theta;
        const double next = theta - e / dtheta_d;
        theta = (next > lo && next < hi) ? next : 0.5 * (lo + hi);
      }
      return false;
    }
  }
  return false;
}

std::string Camera::ImageSizeMismatch(const std::string& name, int width,
                                      int height) const {
  if (width == width_ && height == height_) return "";
  return "image '" + name + "' is " + std::to_string(width) + "x" +
         std::to_string(height) + ", the camera is " + std::to_string(width_) +
         "x" + std::to_string(height_);
}

bool Camera::IsInImage(const Eigen::Vector2d& uv, double margin) const {
  return uv.x() >= margin && uv.y() >= margin &&
         uv.x() <= width_ - 1 - margin && uv.y() <= height_ - 1 - margin;
}

Camera Camera::AtLevel(int level) const {
  if (level < 0 || level >= 31 || (width_ >> level) < 1 ||
      (height_ >> level) < 1) {
    throw std::invalid_argument(
        "Camera::AtLevel: level " + std::to_string(level) + " of a " +
        std::to_string(width_) + "x" + std::to_string(height_) + " camera");
  }
  const double scale = std::ldexp(1.0, -level);
  const Eigen::Vector2d centre =
      PixelAtLevel(Eigen::Vector2d(intrinsics_[2], intrinsics_[3]), level);
  return Camera(
      model_, width_ >> level, height_ >> level,
      {intrinsics_[0] * scale, intrinsics_[1] * scale, centre.x(), centre.y()},
      distortion_);
}

Eigen::Vector2d Camera::PixelAtLevel(const Eigen::Vector2d& uv, int level) {
  return (uv.array() + 0.5) * std::ldexp(1.0, -level) - 0.5;
}

}  // namespace dpba
