#include "common/photometric/frame_manifold.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

namespace dpba {

FrameParameters ToFrameParameters(const SE3& cam_from_world, double a,
                                  double b) {
  const Quat& q = cam_from_world.rotation;
  const Vec3& t = cam_from_world.translation;
  return {q.x(), q.y(), q.z(), q.w(), t.x(), t.y(), t.z(), a, b};
}

SE3 CamFromWorld(const FrameParameters& parameters) {
  return SE3(Eigen::Map<const Quat>(parameters.data()),
             Eigen::Map<const Vec3>(parameters.data() + 4));
}

bool IsFinite(const FrameParameters& parameters) {
  return std::all_of(parameters.begin(), parameters.end(),
                     [](double value) { return std::isfinite(value); });
}

bool FrameManifold::Plus(const double* x, const double* delta,
                         double* x_plus_delta) const {
  const Eigen::Map<const Quat> rotation(x);
  Eigen::Map<Quat> rotation_plus_delta(x_plus_delta);
  rotation_plus_delta =
      (ExpSO3(Eigen::Map<const Vec3>(delta)) * rotation).normalized();
  for (int k = 4; k < kFrameAmbientSize; ++k) {
    x_plus_delta[k] = x[k] + delta[k - 1];
  }
  return true;
}

bool FrameManifold::PlusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, kFrameAmbientSize, kFrameTangentSize,
                           Eigen::RowMajor>>
      J(jacobian);
  J.setZero();
  J.topRows<kFrameTangentSize>().setIdentity();
  return true;
}

bool FrameManifold::Minus(const double* y, const double* x,
                          double* y_minus_x) const {
  const Eigen::Map<const Quat> rotation_y(y);
  const Eigen::Map<const Quat> rotation_x(x);
  Eigen::Map<Vec3> omega(y_minus_x);
  omega = LogSO3(rotation_y * rotation_x.conjugate());
  for (int k = 4; k < kFrameAmbientSize; ++k) {
    y_minus_x[k - 1] = y[k] - x[k];
  }
  return true;
}

bool FrameManifold::MinusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, kFrameTangentSize, kFrameAmbientSize,
                           Eigen::RowMajor>>
      J(jacobian);
  J.setZero();
  J.leftCols<kFrameTangentSize>().setIdentity();
  return true;
}

}  // namespace dpba
