#include "import/loop_alignment.h"

#include <cmath>

#include <Eigen/Cholesky>
#include <opencv2/imgproc.hpp>

#include "common/photometric/photometric_residual.h"
#include "common/util/options.h"

namespace dpba {
namespace importer {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;
constexpr double kConvergedStep = 1e-7;  // norm of the 8-vector update
constexpr double kInitialDamping = 1e-4;

using Vec8 = Eigen::Matrix<double, 8, 1>;
using Mat8 = Eigen::Matrix<double, 8, 8>;

// The state: pose of i in j and affine brightness, I_j ≈ e^a I_i + b.
struct AlignmentState {
  SE3 j_from_i;
  double a = 0.0;
  double b = 0.0;
};

// Pixel of the full-resolution image in pyramid level `scale` = 2^l
// (pixel centres at integers, cv::pyrDown halves about the corner).
Vec2 ToLevel(const Vec2& uv, double scale) {
  return (uv + Vec2(0.5, 0.5)) / scale - Vec2(0.5, 0.5);
}

class Aligner {
 public:
  Aligner(const Image& image_i, const AlignmentPoints& points_i,
          const Camera& camera, double huber_gamma)
      : camera_(camera), gamma_(huber_gamma) {
    for (size_t q = 0; q < points_i.uv.size(); ++q) {
      patches_.push_back(MakeHostPatch(camera, image_i, points_i.uv[q]));
      inv_dist_.push_back(points_i.inv_dist[q]);
    }
  }

  int NumPixels() const {
    int n = 0;
    for (const HostPatch& patch : patches_) {
      for (int k = 0; k < kPatternSize; ++k) n += (patch.valid_mask >> k) & 1;
    }
    return n;
  }

  // Robust cost Σ ρ(r) at `state` on `level`, with the Gauss-Newton system
  // of the IRLS weights when H and g are given; *inliers counts the pixels
  // within γ.
  double Evaluate(const AlignmentState& state, const Image& level, double scale,
                  Mat8* H, Vec8* g, int* inliers) const {
    const Mat3 R = state.j_from_i.RotationMatrix();
    const double gain = std::exp(state.a);
    double cost = 0.0;
    if (H) H->setZero();
    if (g) g->setZero();
    if (inliers) *inliers = 0;
    for (size_t q = 0; q < patches_.size(); ++q) {
      const HostPatch& patch = patches_[q];
      for (int k = 0; k < kPatternSize; ++k) {
        if (!((patch.valid_mask >> k) & 1)) continue;
        const Vec3 bearing(patch.bearing_host[k][0], patch.bearing_host[k][1],
                           patch.bearing_host[k][2]);
        const Vec3 x_j =
            R * (bearing / inv_dist_[q]) + state.j_from_i.translation;
        Vec2 uv;
        Eigen::Matrix<double, 2, 3> d_uv_d_x;
        if (!camera_.Project(x_j, &uv, &d_uv_d_x)) continue;
        const Vec2 uv_level = ToLevel(uv, scale);
        if (!level.InBounds(uv_level.x(), uv_level.y(), 0.0)) continue;
        const Eigen::Vector3f sample = level.Interpolate(
            uv_level.x(), uv_level.y(), ImageInterpolation::kDso);
        const double host = patch.intensity_host[k];
        const double r = sample[0] - gain * host - state.b;
        const double abs_r = std::abs(r);
        cost += HuberNorm(r, gamma_);
        if (inliers && abs_r <= gamma_) ++*inliers;
        if (!H) continue;
        // ∂r/∂(υ, ω) for j_from_i ← (Exp(ω), υ) ∘ j_from_i: ∂x_j = υ − [x_j]×ω.
        const Eigen::RowVector2d d_r_d_uv =
            Eigen::RowVector2d(sample[1], sample[2]) / scale;
        const Eigen::RowVector3d d_r_d_x = d_r_d_uv * d_uv_d_x;
        Vec8 J;
        J.head<3>() = d_r_d_x.transpose();
        J.segment<3>(3) = (d_r_d_x * -Hat(x_j)).transpose();
        J[6] = -gain * host;
        J[7] = -1.0;
        const double w = abs_r <= gamma_ ? 1.0 : gamma_ / abs_r;
        H->selfadjointView<Eigen::Lower>().rankUpdate(J, w);
        *g += w * r * J;
      }
    }
    if (H) *H = H->selfadjointView<Eigen::Lower>();
    return cost;
  }

 private:
  const Camera& camera_;
  double gamma_;
  std::vector<HostPatch> patches_;
  std::vector<double> inv_dist_;
};

AlignmentState Step(const AlignmentState& state, const Vec8& delta) {
  AlignmentState next;
  const Quat rotation = ExpSO3(delta.segment<3>(3));
  next.j_from_i = SE3(rotation * state.j_from_i.rotation,
                      rotation * state.j_from_i.translation + delta.head<3>());
  next.a = state.a + delta[6];
  next.b = state.b + delta[7];
  return next;
}

}  // namespace

bool LoopAlignmentOptions::Check(std::string* why) const {
  return CheckField(pyramid_levels >= 1, "pyramid_levels", ">= 1",
                    pyramid_levels, why) &&
         CheckField(max_iterations >= 1, "max_iterations", ">= 1",
                    max_iterations, why) &&
         CheckField(huber_gamma > 0.0, "huber_gamma", "> 0", huber_gamma,
                    why) &&
         CheckField(min_inlier_fraction >= 0.0 && min_inlier_fraction <= 1.0,
                    "min_inlier_fraction", "in [0, 1]", min_inlier_fraction,
                    why) &&
         CheckField(max_rotation_change_deg > 0.0, "max_rotation_change_deg",
                    "> 0", max_rotation_change_deg, why) &&
         CheckField(max_translation_change > 0.0, "max_translation_change",
                    "> 0", max_translation_change, why);
}

LoopAlignment AlignLoop(const Image& image_i, const AlignmentPoints& points_i,
                        const cv::Mat& image_j, const Camera& camera,
                        const SE3& j_from_i_start,
                        const LoopAlignmentOptions& options) {
  const Aligner aligner(image_i, points_i, camera, options.huber_gamma);
  std::vector<Image> pyramid{Image(image_j)};
  cv::Mat finer = image_j;
  for (int l = 1; l < options.pyramid_levels; ++l) {
    cv::Mat coarser;
    cv::pyrDown(finer, coarser);
    pyramid.emplace_back(coarser);
    finer = coarser;
  }
  AlignmentState state;
  state.j_from_i = j_from_i_start;
  // Coarse to fine: Levenberg-Marquardt on the IRLS system per level.
  for (int l = options.pyramid_levels - 1; l >= 0; --l) {
    const Image& level = pyramid[l];
    const double scale = std::ldexp(1.0, l);
    double lambda = kInitialDamping;
    Mat8 H;
    Vec8 g;
    double cost = aligner.Evaluate(state, level, scale, &H, &g, nullptr);
    for (int it = 0; it < options.max_iterations; ++it) {
      Mat8 damped = H;
      damped.diagonal() *= 1.0 + lambda;
      const Vec8 delta = damped.ldlt().solve(-g);
      if (!delta.allFinite()) break;
      const AlignmentState next = Step(state, delta);
      const double next_cost =
          aligner.Evaluate(next, level, scale, nullptr, nullptr, nullptr);
      if (next_cost < cost) {
        state = next;
        lambda = std::max(1e-8, 0.1 * lambda);
        cost = aligner.Evaluate(state, level, scale, &H, &g, nullptr);
        if (delta.norm() < kConvergedStep) break;
      } else {
        lambda *= 10.0;
        if (lambda > 1e8) break;
      }
    }
  }
  LoopAlignment result;
  int inliers = 0;
  aligner.Evaluate(state, pyramid[0], 1.0, nullptr, nullptr, &inliers);
  const int pixels = aligner.NumPixels();
  result.inlier_fraction =
      pixels > 0 ? static_cast<double>(inliers) / pixels : 0.0;
  const SE3 change = state.j_from_i * j_from_i_start.Inverse();
  result.rotation_change_deg = LogSO3(change.rotation).norm() * kRadToDeg;
  result.translation_change =
      (state.j_from_i.translation - j_from_i_start.translation).norm();
  if (result.inlier_fraction >= options.min_inlier_fraction &&
      result.rotation_change_deg <= options.max_rotation_change_deg &&
      result.translation_change <= options.max_translation_change) {
    result.j_from_i = state.j_from_i;
  }
  return result;
}

}  // namespace importer
}  // namespace dpba
