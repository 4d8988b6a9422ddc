#include "common/geometry/geometry.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/SVD>

namespace dpba {

Quat ExpSO3(const Vec3& omega) {
  const double theta_sq = omega.squaredNorm();
  const double theta = std::sqrt(theta_sq);
  // q = (cos(theta/2), sin(theta/2)/theta * omega); below the threshold the
  // Taylor terms of fourth order are under double precision.
  double real;
  double imag_factor;
  if (theta < 1e-4) {
    real = 1.0 - theta_sq / 8.0;
    imag_factor = 0.5 - theta_sq / 48.0;
  } else {
    real = std::cos(0.5 * theta);
    imag_factor = std::sin(0.5 * theta) / theta;
  }
  const Vec3 imag = imag_factor * omega;
  return Quat(real, imag.x(), imag.y(), imag.z()).normalized();
}

Vec3 LogSO3(const Quat& q_in) {
  // q and -q are the same rotation; w >= 0 gives an angle in [0, pi].
  const Quat q = q_in.w() < 0.0 ? Quat(-q_in.coeffs()) : q_in;
  const Vec3 imag = q.vec();
  const double sin_half = imag.norm();
  const double w = q.w();
  if (sin_half < 1e-8) {
    // theta/sin(theta/2) -> 2/w (1 - sin_half^2 / (3 w^2)) as theta -> 0.
    return (2.0 / w) * (1.0 - sin_half * sin_half / (3.0 * w * w)) * imag;
  }
  // atan2 stays accurate near pi, where w -> 0 and acos(w) would not.
  const double theta = 2.0 * std::atan2(sin_half, w);
  return (theta / sin_half) * imag;
}

Mat3 Hat(const Vec3& v) {
  Mat3 m;
  m << 0.0, -v.z(), v.y(),  //
      v.z(), 0.0, -v.x(),   //
      -v.y(), v.x(), 0.0;
  return m;
}

Mat3 ProjectToSO3(const Mat3& m) {
  const Eigen::JacobiSVD<Mat3> svd(m,
                                   Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Mat3& U = svd.matrixU();
  const Mat3& V = svd.matrixV();
  // The nearest rotation is U diag(1, 1, det(U V^T)) V^T (suppl. eq. 21).
  Vec3 signs(1.0, 1.0, (U * V.transpose()).determinant() < 0.0 ? -1.0 : 1.0);
  return U * signs.asDiagonal() * V.transpose();
}

Sim3 UmeyamaAlignment(const std::vector<Vec3>& src,
                      const std::vector<Vec3>& dst, bool with_scale) {
  if (src.size() != dst.size()) {
    throw std::invalid_argument(
        "UmeyamaAlignment: " + std::to_string(src.size()) +
        " source points but " + std::to_string(dst.size()) + " target points");
  }
  if (src.size() < 3) {
    throw std::invalid_argument(
        "UmeyamaAlignment: needs at least 3 points, got " +
        std::to_string(src.size()));
  }
  const double n = static_cast<double>(src.size());
  Vec3 mean_src = Vec3::Zero();
  Vec3 mean_dst = Vec3::Zero();
  for (size_t i = 0; i < src.size(); ++i) {
    mean_src += src[i];
    mean_dst += dst[i];
  }
  mean_src /= n;
  mean_dst /= n;

  // Cross-covariance Sigma = 1/n sum (dst - mean_dst)(src - mean_src)^T and
  // the source variance, as in Umeyama (1991).
  Mat3 sigma = Mat3::Zero();
  double var_src = 0.0;
  for (size_t i = 0; i < src.size(); ++i) {
    const Vec3 src_centered = src[i] - mean_src;
    sigma += (dst[i] - mean_dst) * src_centered.transpose();
    var_src += src_centered.squaredNorm();
  }
  sigma /= n;
  var_src /= n;
  if (with_scale && !(var_src > 0.0)) {
    throw std::invalid_argument(
        "UmeyamaAlignment: source points coincide, scale is undetermined");
  }

  const Eigen::JacobiSVD<Mat3> svd(sigma,
                                   Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Mat3& U = svd.matrixU();
  const Mat3& V = svd.matrixV();
  // S flips the last axis when U V^T would be a reflection; the product of
  // determinants also covers a rank-deficient Sigma.
  Vec3 s_diag(1.0, 1.0, U.determinant() * V.determinant() < 0.0 ? -1.0 : 1.0);
  const Mat3 R = U * s_diag.asDiagonal() * V.transpose();
  const double scale =
      with_scale ? svd.singularValues().dot(s_diag) / var_src : 1.0;
  const Vec3 t = mean_dst - scale * (R * mean_src);
  return Sim3(Quat(R), t, scale);
}

}  // namespace dpba
