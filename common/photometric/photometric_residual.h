// The photometric residual F_{i,q,j} of eq. (2)-(3) for Ceres, with analytic
// and autodiff Jacobians, and the cost of eq. (1) without Ceres.
//
// One residual block per observation (point q hosted in frame i, seen in
// target frame j), 8 residuals over DSO's pattern N_q:
//   r_k = (I_j(p'_k) - b_j) - exp(a_j - a_i) (I_i(p_k) - b_i),
//   p'_k = Π(R_ji f_k + d_q t_ji),  f_k = Π⁻¹(p_k),  (R_ji, t_ji) = T_j T_i⁻¹.
// Π is scale invariant, so Π(Y) with Y = R_ji f_k + d_q t_ji = d_q X_target
// is the projection of the metric point X_target = T_ji (f_k / d_q).
//
// Huber norm per pattern pixel (inside the sum of eq. 2). With
//   ρ(r) = r²  for |r| <= γ,   2γ|r| - γ²  otherwise
// (the paper's ||r||_γ), each pattern pixel's residual returned to Ceres is
//   f_k = sqrt(w) sign(r_k) sqrt(ρ(r_k)),
// so Σ_k f_k² = w Σ_k ρ(r_k) = w F_{i,q,j}, with w the weight 1/n_iqj of
// eq. (6) (1 in the central problem). The Jacobian is the exact derivative
// of f_k: ∂f_k = sqrt(w) s_k ∂r_k with s_k = 1 for |r_k| <= γ and
// s_k = γ / sqrt(2γ|r_k| - γ²) otherwise (continuous at |r_k| = γ). Ceres'
// LM is thus exact Gauss-Newton/LM on this reformulation: its gradient is
// exactly that of eq. (1), so the gradient tolerance and the step-quality
// ratio are meaningful. (DSO's IRLS keeps the weight γ/|r| constant
// instead: the same gradient, and up to twice this curvature for outliers,
// γ/|r| against γ/(2|r| - γ).) No Ceres LossFunction is used with these
// blocks.
//
// Outlier threshold τ (photometric.outlier_threshold, off by default): a
// pattern pixel with |r_k| > τ >= γ costs the constant ρ(τ) with a zero
// Jacobian row, f_k = sqrt(w) sign(r_k) sqrt(ρ(τ)), like DSO dropping
// residuals above its outlier energy threshold. It stops occlusions and
// viewpoint changes on real images, which Huber's linear tail still lets
// pull with the force γ each, from biasing the solution. τ = 0 keeps the
// plain Huber norm of eq. (2).
//
// Cost relation: Ceres minimises 0.5 Σ_blocks Σ_k f_k², so
//   reported cost (eq. 1 or the weighted sum of eq. 7) = 2 × Ceres' cost,
// and EvaluatePhotometricCost returns the former.
//
// Invalid pattern pixels contribute f_k = 0 and a zero Jacobian row, never
// failing the block: projections behind the camera (or outside the camera
// model's domain), projections outside the target image shrunk by
// target_margin_px, and host pattern pixels outside the host image.
//
// Jacobians are w.r.t. d_q and the 8-dof frame tangent of FrameManifold
// (frame_manifold.h) for PhotometricCostFunction, and w.r.t. the 9 ambient
// coordinates for PhotometricAutoDiffCost (use TrueFrameManifold with it).
// Image gradients are the bilinearly interpolated central differences of
// Image::Interpolate (not the derivative of the bilinear intensity), in both
// paths, so the two agree.
#pragma once

#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <ceres/jet.h>
#include <ceres/manifold.h>
#include <ceres/sized_cost_function.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/geometry/camera.h"
#include "common/geometry/image.h"
#include "common/photometric/frame_manifold.h"

namespace dpba {

enum class PhotometricJacobians { kAnalytic, kAutodiff };
// "analytic" | "autodiff"; FromString is false on unknown.
std::string ToString(PhotometricJacobians jacobians);
bool FromString(const std::string& name, PhotometricJacobians* jacobians);

struct PhotometricOptions {
  double huber_gamma = 5.0;        // grey levels (0..255), > 0 (Table 4)
  double target_margin_px = 2.0;   // px from the image border, >= 1
  double outlier_threshold = 0.0;  // grey levels τ, 0 (off) or >= huber_gamma
  PhotometricJacobians jacobians = PhotometricJacobians::kAnalytic;
  ImageInterpolation interpolation = ImageInterpolation::kDso;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("huber_gamma", &huber_gamma,
      "grey levels, > 0, Huber threshold gamma of eq. (2)");
    v("target_margin_px", &target_margin_px,
      "px, >= 1, projections closer to the target image border are invalid");
    v("outlier_threshold", &outlier_threshold,
      "grey levels, 0 (off: plain Huber) or >= huber_gamma: a pattern pixel "
      "with a larger |residual| costs a constant, DSO's outlier rejection");
    v("jacobians", &jacobians,
      "analytic (FrameManifold) or autodiff (Ceres Jets, reference)");
    v("interpolation", &interpolation,
      "dso (bilinear intensity, interpolated central differences as its "
      "gradient), bilinear or bicubic (Catmull-Rom; both with the "
      "intensity's own derivative): how I_j of eq. (2) is read");
  }
  bool Check(std::string* why) const;
};

// DSO's 8-pixel pattern N_q, offsets (du, dv) from the host pixel.
constexpr int kPatternSize = 8;
constexpr std::array<std::array<int, 2>, kPatternSize> kPattern = {
    {{0, -2}, {-1, -1}, {1, -1}, {-2, 0}, {0, 0}, {2, 0}, {-1, 1}, {0, 2}}};
// The pattern pixel at the point's own host pixel.
constexpr int kPatternCentre = 4;
static_assert(kPattern[kPatternCentre][0] == 0 &&
              kPattern[kPatternCentre][1] == 0);

// ρ(r) of the file comment (the paper's ||r||_γ).
inline double HuberNorm(double r, double gamma) {
  const double abs_r = std::abs(r);
  return abs_r <= gamma ? r * r : gamma * (2.0 * abs_r - gamma);
}

// ρ(r) capped at ρ(τ) beyond the outlier threshold τ (file comment); τ = 0:
// HuberNorm.
inline double RobustNorm(double r, double gamma, double outlier_threshold) {
  return outlier_threshold > 0.0 && std::abs(r) > outlier_threshold
             ? HuberNorm(outlier_threshold, gamma)
             : HuberNorm(r, gamma);
}

// The constants of a point's pattern in its host frame, shared by all of the
// point's observations: unit bearings f_k and intensities I_i(p_k). Floats
// keep the patches small (a bearing error of 6e-8 rad, ~3e-5 px).
struct HostPatch {
  float bearing_host[kPatternSize][3] = {};
  float intensity_host[kPatternSize] = {};
  // Bit k: p_k is inside the host image (Image::InBounds with margin 0) and
  // Camera::Unproject succeeded. Cleared bits are invalid pixels.
  uint8_t valid_mask = 0;
};

HostPatch MakeHostPatch(const Camera& camera, const Image& host_image,
                        const Eigen::Vector2d& uv_host);

// Invalid pattern pixels met by Evaluate, summed over all blocks and calls
// sharing it (relaxed atomics; reset by the caller). Host pixels outside
// the host image count as out of image.
struct PhotometricStats {
  std::atomic<int64_t> num_out_of_image{0};
  std::atomic<int64_t> num_behind_camera{0};  // or outside the model domain
};

// What the residual blocks of one target frame j share: the camera, I_j,
// the options and the counters. camera, image and stats (may be null) are
// not owned and must outlive the blocks; image may be null for a frame
// that is never a target.
struct PhotometricTarget {
  // Throws std::invalid_argument on failed options or a null camera.
  PhotometricTarget(const Camera* camera, const Image* image,
                    const PhotometricOptions& options,
                    PhotometricStats* stats = nullptr);

  const Camera* camera;
  const Image* image;
  PhotometricStats* stats;
  double huber_gamma;
  // τ, +inf when the option is 0 (off), so that |r| > outlier_threshold
  // alone tells an outlier.
  double outlier_threshold;
  double outlier_cost;  // ρ(τ)
  ImageInterpolation interpolation;
  // Image::InBounds margin: target_margin_px - 1, since InBounds already
  // keeps 1 px from the border.
  double inbounds_margin;
};

// What a residual block needs besides its parameters. The host patch is
// the point's, shared by all its observations (not copied: blocks stay
// small); patch and target are not owned and must outlive the block.
struct PhotometricBlockData {
  // Throws std::invalid_argument on a null pointer, a target without image
  // or a weight <= 0.
  PhotometricBlockData(const HostPatch* patch, const PhotometricTarget* target,
                       double weight);

  const HostPatch* patch;
  const PhotometricTarget* target;
  double sqrt_weight;  // sqrt(1/n_iqj), eq. (6)
};

// The constants of eq. (2)-(3) that all observations of one host frame i in
// one target frame j share.
struct HostTargetPose {
  // host, target: the frames' 9 ambient values (frame_manifold.h).
  HostTargetPose(const double* host, const double* target);

  // The host frame's Jacobian row from the target frame's, both in
  // FrameManifold's tangent: ∂f/∂δ_i = M ∂f/∂δ_j with
  // M = −diag(R_jiᵀ, R_jiᵀ, 1, e) (docs/design.md "Jacobians": the host's
  // (δω, δt) columns are −R_jiᵀ times the target's, since
  // Y − d t_j = R_ji (f − d t_i); ∂r/∂a_i = −∂r/∂a_j, ∂r/∂b_i = −e ∂r/∂b_j).
  Eigen::Matrix<double, kFrameTangentSize, kFrameTangentSize> HostFromTarget()
      const;

  Eigen::Matrix3d R_ji;  // (R_ji, t_ji) = T_j T_i⁻¹ (eq. 3)
  Eigen::Vector3d t_ji;
  Eigen::Vector3d t_i;  // the frames' own translations
  Eigen::Vector3d t_j;
  double brightness;  // e = exp(a_j − a_i)
  double b_i;
  double b_j;
};

// Pattern pixels of one observation by kind.
struct PhotometricPixelCounts {
  int num_valid = 0;
  int num_out_of_image = 0;  // also host pixels outside the host image
  int num_behind_camera = 0;
};

// The residuals f_k of one observation (file comment) at the pose of its
// host-target pair and d_q = inv_dist, and for each non-null pointer its
// Jacobian rows: J_host and J_target row-major 8x9 in FrameManifold's
// tangent convention (0 in the ninth column), J_inv_dist 8x1. Counts the
// invalid pixels without adding them to any PhotometricStats.
PhotometricPixelCounts EvaluatePhotometricPatch(
    const HostPatch& patch, const PhotometricTarget& target, double sqrt_weight,
    const HostTargetPose& pose, double inv_dist, double* residuals,
    double* J_host = nullptr, double* J_target = nullptr,
    double* J_inv_dist = nullptr);

// Image::Prefetch of the target pixels of an observation's pattern, around
// the projection of its centre pixel: called an observation ahead of
// EvaluatePhotometricPatch, it hides the target image's cache misses.
void PrefetchPhotometricPatch(const HostPatch& patch,
                              const PhotometricTarget& target,
                              const HostTargetPose& pose, double inv_dist);

// Parameter blocks: host frame (9), target frame (9), [d_q] (1); see
// frame_manifold.h. Jacobians are in FrameManifold's tangent convention:
// the frame Jacobians are row-major 8x9 with ∂f/∂(δω, δt, δa, δb) in the
// first 8 columns and 0 in the ninth. Use FrameManifold for the frame blocks.
// d_q must stay positive (the problem builder bounds it).
class PhotometricCostFunction final
    : public ceres::SizedCostFunction<kPatternSize, kFrameAmbientSize,
                                      kFrameAmbientSize, 1> {
 public:
  PhotometricCostFunction(const HostPatch* patch,
                          const PhotometricTarget* target, double weight)
      : data_(patch, target, weight) {}

  // Always true; invalid pattern pixels are zero rows.
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  PhotometricBlockData data_;
};

namespace photometric_internal {

inline double ScalarPart(double x) { return x; }
template <typename T, int N>
double ScalarPart(const ceres::Jet<T, N>& x) {
  return x.a;
}

void CountInvalid(PhotometricStats* stats, int num_out_of_image,
                  int num_behind_camera);

}  // namespace photometric_internal

// The same residual as PhotometricCostFunction for ceres::AutoDiffCostFunction
// (templated Camera::Project, intensity interpolated on Jets with the
// interpolated image gradient as its derivative). Its Jacobians are ambient:
// use TrueFrameManifold for the frame blocks.
class PhotometricAutoDiffCost {
 public:
  explicit PhotometricAutoDiffCost(const PhotometricBlockData& data)
      : data_(data) {}

  static ceres::CostFunction* Create(const HostPatch* patch,
                                     const PhotometricTarget* target,
                                     double weight);

  template <typename T>
  bool operator()(const T* host, const T* target, const T* inv_dist,
                  T* residuals) const;

 private:
  PhotometricBlockData data_;
};

// The cost function of `jacobians` (the caller or Ceres owns it), and the
// frame manifold it needs.
ceres::CostFunction* CreatePhotometricCostFunction(
    const HostPatch* patch, const PhotometricTarget* target, double weight,
    PhotometricJacobians jacobians);
ceres::Manifold* CreateFrameManifold(PhotometricJacobians jacobians);

// One observation F_{i,q,j} by index.
struct PhotometricObservation {
  int64_t host = 0;     // frame index of the point's host i
  int64_t point = 0;    // point index q (patches, inv_dist)
  int64_t target = 0;   // frame index of the target j
  double weight = 1.0;  // 1/n_iqj of eq. (6), > 0; 1 in the central problem
};

struct PhotometricCostSummary {
  double cost = 0.0;  // Σ_obs weight Σ_k ρ(r_k): eq. (1) = 2 × Ceres' cost
  int64_t num_valid = 0;  // pattern pixels
  int64_t num_out_of_image = 0;
  int64_t num_behind_camera = 0;
};

// Eq. (1) (the residual sum of eq. 7 with weights) for any state, exactly as
// the residual blocks evaluate it. Indexed data: images and frames per frame
// (images[j] may be null for frames that are never targets), patches and
// inv_dist per point. Throws std::invalid_argument on an index out of range,
// a missing target image or a size mismatch. num_threads >= 1.
PhotometricCostSummary EvaluatePhotometricCost(
    const Camera& camera, const std::vector<const Image*>& images,
    const std::vector<FrameParameters>& frames,
    const std::vector<HostPatch>& patches, const std::vector<double>& inv_dist,
    const std::vector<PhotometricObservation>& observations,
    const PhotometricOptions& options, int num_threads = 1);

template <typename T>
bool PhotometricAutoDiffCost::operator()(const T* host, const T* target,
                                         const T* inv_dist,
                                         T* residuals) const {
  using photometric_internal::ScalarPart;
  using std::exp;
  using std::sqrt;
  using Mat3T = Eigen::Matrix<T, 3, 3>;
  using Vec3T = Eigen::Matrix<T, 3, 1>;
  const Mat3T R_i =
      Eigen::Map<const Eigen::Quaternion<T>>(host).toRotationMatrix();
  const Mat3T R_j =
      Eigen::Map<const Eigen::Quaternion<T>>(target).toRotationMatrix();
  const Mat3T R_ji = R_j * R_i.transpose();
  const Vec3T t_ji = Eigen::Map<const Vec3T>(target + 4) -
                     R_ji * Eigen::Map<const Vec3T>(host + 4);
  const T& d = inv_dist[0];
  const T brightness = exp(target[7] - host[7]);
  const HostPatch& patch = *data_.patch;
  const PhotometricTarget& target_data = *data_.target;
  const double gamma = target_data.huber_gamma;
  int num_out_of_image = 0;
  int num_behind_camera = 0;
  for (int k = 0; k < kPatternSize; ++k) {
    residuals[k] = T(0.0);
    if (!(patch.valid_mask & (1u << k))) {
      ++num_out_of_image;
      continue;
    }
    const float* f = patch.bearing_host[k];
    const Vec3T bearing(T(static_cast<double>(f[0])),
                        T(static_cast<double>(f[1])),
                        T(static_cast<double>(f[2])));
    const Vec3T Y = R_ji * bearing + d * t_ji;
    T uv[2];
    if (!target_data.camera->Project(Y.data(), uv)) {
      ++num_behind_camera;
      continue;
    }
    const double u = ScalarPart(uv[0]);
    const double v = ScalarPart(uv[1]);
    if (!target_data.image->InBounds(u, v, target_data.inbounds_margin)) {
      ++num_out_of_image;
      continue;
    }
    const Eigen::Vector3f I =
        target_data.image->Interpolate(u, v, target_data.interpolation);
    // Value: the interpolated intensity; derivative: Interpolate's gradient.
    const T intensity = static_cast<double>(I[0]) +
                        static_cast<double>(I[1]) * (uv[0] - u) +
                        static_cast<double>(I[2]) * (uv[1] - v);
    const T r =
        (intensity - target[8]) -
        brightness * (static_cast<double>(patch.intensity_host[k]) - host[8]);
    const double r0 = ScalarPart(r);
    T f_k;
    if (std::abs(r0) <= gamma) {
      f_k = r;
    } else if (std::abs(r0) > target_data.outlier_threshold) {
      f_k = T(std::copysign(std::sqrt(target_data.outlier_cost), r0));
    } else {
      const T root = sqrt(2.0 * gamma * (r0 < 0.0 ? -r : r) - gamma * gamma);
      f_k = r0 < 0.0 ? -root : root;
    }
    residuals[k] = data_.sqrt_weight * f_k;
  }
  photometric_internal::CountInvalid(target_data.stats, num_out_of_image,
                                     num_behind_camera);
  return true;
}

}  // namespace dpba
