// Rigid and similarity transforms, SO(3) helpers and Umeyama alignment.
// Naming: `b_from_a` maps coordinates in frame a to frame b, so
// `cam_from_world * X_world = X_cam` (the paper's T_i is cam_from_world).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace dpba {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

// Rigid transform x_b = R x_a + t.
struct SE3 {
  Quat rotation = Quat::Identity();
  Vec3 translation = Vec3::Zero();

  SE3() = default;
  SE3(const Quat& q, const Vec3& t)
      : rotation(q.normalized()), translation(t) {}

  Vec3 operator*(const Vec3& x) const { return rotation * x + translation; }
  SE3 operator*(const SE3& other) const {
    return SE3(rotation * other.rotation,
               rotation * other.translation + translation);
  }
  SE3 Inverse() const {
    const Quat q_inv = rotation.conjugate();
    return SE3(q_inv, -(q_inv * translation));
  }
  Mat3 RotationMatrix() const { return rotation.toRotationMatrix(); }
};

// Similarity transform x_b = s R x_a + t.
struct Sim3 {
  Quat rotation = Quat::Identity();
  Vec3 translation = Vec3::Zero();
  double scale = 1.0;

  Sim3() = default;
  Sim3(const Quat& q, const Vec3& t, double s)
      : rotation(q.normalized()), translation(t), scale(s) {}

  Vec3 operator*(const Vec3& x) const {
    return scale * (rotation * x) + translation;
  }
  Sim3 operator*(const Sim3& other) const {
    return Sim3(rotation * other.rotation,
                scale * (rotation * other.translation) + translation,
                scale * other.scale);
  }
  Sim3 Inverse() const {
    const Quat q_inv = rotation.conjugate();
    return Sim3(q_inv, -(q_inv * translation) / scale, 1.0 / scale);
  }
};

// Rotation vector (axis * angle) <-> rotation, numerically safe near zero.
Quat ExpSO3(const Vec3& omega);
Vec3 LogSO3(const Quat& q);
Mat3 Hat(const Vec3& v);

// Metric projection of a 3x3 matrix onto SO(3) under the Frobenius norm
// (suppl. eq. 21), by SVD with a determinant correction.
Mat3 ProjectToSO3(const Mat3& m);

// Least-squares alignment dst ≈ s R src + t (Umeyama 1991). With
// `with_scale` false, s = 1 (SE(3) alignment). Needs >= 3 points, not all
// collinear for a unique rotation; src and dst have the same size.
Sim3 UmeyamaAlignment(const std::vector<Vec3>& src,
                      const std::vector<Vec3>& dst, bool with_scale);

}  // namespace dpba
