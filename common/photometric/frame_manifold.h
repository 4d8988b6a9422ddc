// The Ceres parameter block of one frame Θ_i (paper sec. 3.4) and its
// manifolds.
//
// Block layout (9 doubles): [qx, qy, qz, qw, tx, ty, tz, a, b], where
// (q, t) is cam_from_world (the paper's T_i, Eigen quaternion storage order)
// and a, b is the affine brightness of eq. (2).
//
// Tangent (8): δ = (δω, δt, δa, δb) with
//   R ← ExpSO3(δω) R,  t ← t + δt,  a ← a + δa,  b ← b + δb.
// The rotation is perturbed on the left, as ceres::EigenQuaternionManifold
// does; note that Ceres' quaternion tangent is half the rotation vector:
// EigenQuaternionManifold::Plus(q, δ) = ExpSO3(2 δ) q.
#pragma once

#include <array>

#include <ceres/manifold.h>
#include <ceres/product_manifold.h>

#include "common/geometry/geometry.h"

namespace dpba {

using FrameParameters = std::array<double, 9>;
constexpr int kFrameAmbientSize = 9;
constexpr int kFrameTangentSize = 8;

FrameParameters ToFrameParameters(const SE3& cam_from_world, double a,
                                  double b);
SE3 CamFromWorld(const FrameParameters& parameters);
// Every coefficient is finite.
bool IsFinite(const FrameParameters& parameters);

// Manifold of the frame block for cost functions that write their Jacobians
// directly in the tangent δ (PhotometricCostFunction): a cost function
// following this convention fills the first 8 of the 9 ambient columns with
// ∂r/∂δ and sets the ninth column to zero. PlusJacobian is then [I_8; 0]
// (9x8), so Ceres' chain rule J_ambient · PlusJacobian just copies the
// tangent Jacobian. MinusJacobian is [I_8, 0] to match.
//
// Only valid with cost functions that follow this convention: a cost
// function with true ambient (quaternion) Jacobians, e.g. an autodiff one,
// gets wrong tangent Jacobians with this manifold and must use
// TrueFrameManifold instead.
class FrameManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return kFrameAmbientSize; }
  int TangentSize() const override { return kFrameTangentSize; }
  // Plus as in the file comment; the quaternion is renormalised.
  bool Plus(const double* x, const double* delta,
            double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  // δω = LogSO3(R_y R_x^T), δt = t_y - t_x, δa = a_y - a_x, δb = b_y - b_x.
  bool Minus(const double* y, const double* x,
             double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

// The geometrically exact manifold of the same block, for cost functions with
// ambient Jacobians (PhotometricAutoDiffCost). Its rotation tangent is
// Ceres' half-angle one: Plus(x, (δω/2, δt, δa, δb)) equals
// FrameManifold::Plus(x, (δω, δt, δa, δb)).
using TrueFrameManifold = ceres::ProductManifold<ceres::EigenQuaternionManifold,
                                                 ceres::EuclideanManifold<5>>;

}  // namespace dpba
