#include "common/photometric/photometric_residual.h"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <thread>

#include <ceres/autodiff_cost_function.h>

#include "common/util/enum_names.h"
#include "common/util/options.h"

namespace dpba {
namespace {

using Mat23 = Eigen::Matrix<double, 2, 3>;
using RowJacobian = Eigen::Matrix<double, 1, kFrameAmbientSize>;

// EvaluatePhotometricPatch with the Jacobians (kJacobians) or without.
//
// With Y = R_ji f + d t_ji = d X_target and the row
// w = sqrt(weight) s_k ∇I_j^T ∂Π/∂Y (∂f/∂Y):
//   target T_j ← (Exp(δω) R_j, t_j + δt):  ∂Y/∂δω = -[Y - d t_j]×,
//       ∂Y/∂δt = d I, so ∂f/∂δω = (Y - d t_j) × w, ∂f/∂δt = d w;
//   host T_i ← (Exp(δω) R_i, t_i + δt):  ∂Y/∂δω = R_ji [f - d t_i]×,
//       ∂Y/∂δt = -d R_ji, so with u = R_ji^T w: ∂f/∂δω = u × (f - d t_i),
//       ∂f/∂δt = -d u;
//   ∂Y/∂d = t_ji, so ∂f/∂d = w · t_ji;
//   affine (eq. 2): ∂r/∂a_j = -e (I_i - b_i) = -∂r/∂a_i, ∂r/∂b_j = -1,
//       ∂r/∂b_i = e, with e = exp(a_j - a_i).
template <bool kJacobians>
PhotometricPixelCounts EvaluatePatch(
    const HostPatch& patch, const PhotometricTarget& target_data,
    double sqrt_weight, const HostTargetPose& pose, double inv_dist,
    double* residuals, double* J_host, double* J_target, double* J_inv_dist) {
  const Camera& camera = *target_data.camera;
  const Image& target_image = *target_data.image;
  const double gamma = target_data.huber_gamma;
  const Mat3& R_ji = pose.R_ji;
  const Vec3& t_ji = pose.t_ji;
  const double d = inv_dist;
  const double brightness = pose.brightness;
  const Vec3 d_t_ji = d * t_ji;

  // Three passes: project all pixels, then interpolate all of them (their
  // independent image loads overlap, which matters as the target image is
  // usually not in cache), then the residuals and Jacobians.
  Vec3 Y[kPatternSize];
  Vec2 uv[kPatternSize];
  Mat23 J_uv_Y[kPatternSize];
  // (I, dI/du, dI/dv) with kJacobians, else only I[k][0] is set.
  Eigen::Vector3f I[kPatternSize];
  bool valid[kPatternSize];
  PhotometricPixelCounts counts;
  for (int k = 0; k < kPatternSize; ++k) {
    valid[k] = false;
    if (!(patch.valid_mask & (1u << k))) {
      ++counts.num_out_of_image;
      continue;
    }
    const float* f = patch.bearing_host[k];
    Y[k] = R_ji * Vec3(f[0], f[1], f[2]) + d_t_ji;
    if (!camera.Project(Y[k], &uv[k], kJacobians ? &J_uv_Y[k] : nullptr)) {
      ++counts.num_behind_camera;
      continue;
    }
    if (!target_image.InBounds(uv[k].x(), uv[k].y(),
                               target_data.inbounds_margin)) {
      ++counts.num_out_of_image;
      continue;
    }
    valid[k] = true;
    ++counts.num_valid;
  }
  for (int k = 0; k < kPatternSize; ++k) {
    if (!valid[k]) continue;
    if (kJacobians) {
      I[k] = target_image.Interpolate(uv[k].x(), uv[k].y(),
                                      target_data.interpolation);
    } else {
      I[k][0] = target_image.InterpolateIntensity(uv[k].x(), uv[k].y(),
                                                  target_data.interpolation);
    }
  }

  const Vec3 d_t_i = d * pose.t_i;
  const Vec3 d_t_j = d * pose.t_j;
  for (int k = 0; k < kPatternSize; ++k) {
    if (!valid[k]) {
      residuals[k] = 0.0;
      if (!kJacobians) continue;
      if (J_host != nullptr) {
        Eigen::Map<RowJacobian>(J_host + k * kFrameAmbientSize).setZero();
      }
      if (J_target != nullptr) {
        Eigen::Map<RowJacobian>(J_target + k * kFrameAmbientSize).setZero();
      }
      if (J_inv_dist != nullptr) J_inv_dist[k] = 0.0;
      continue;
    }
    const double host_term = patch.intensity_host[k] - pose.b_i;
    const double r = (I[k][0] - pose.b_j) - brightness * host_term;
    const double abs_r = std::abs(r);
    double f_k = r;
    double s_k = 1.0;
    if (abs_r > target_data.outlier_threshold) {
      f_k = std::copysign(std::sqrt(target_data.outlier_cost), r);
      s_k = 0.0;  // every Jacobian entry is a multiple of s_k
    } else if (abs_r > gamma) {
      const double root = std::sqrt(gamma * (2.0 * abs_r - gamma));
      f_k = std::copysign(root, r);
      s_k = gamma / root;
    }
    residuals[k] = sqrt_weight * f_k;
    if (!kJacobians) continue;

    const double scale = sqrt_weight * s_k;
    const Eigen::RowVector2d gradient(I[k][1], I[k][2]);
    const Vec3 w = scale * (gradient * J_uv_Y[k]).transpose();
    if (J_host != nullptr) {
      const float* f = patch.bearing_host[k];
      const Vec3 u = R_ji.transpose() * w;
      double* row = J_host + k * kFrameAmbientSize;
      Eigen::Map<Vec3> J_rotation(row);
      Eigen::Map<Vec3> J_translation(row + 3);
      J_rotation = u.cross(Vec3(f[0], f[1], f[2]) - d_t_i);
      J_translation = -d * u;
      row[6] = scale * brightness * host_term;
      row[7] = scale * brightness;
      row[8] = 0.0;
    }
    if (J_target != nullptr) {
      double* row = J_target + k * kFrameAmbientSize;
      Eigen::Map<Vec3> J_rotation(row);
      Eigen::Map<Vec3> J_translation(row + 3);
      J_rotation = (Y[k] - d_t_j).cross(w);
      J_translation = d * w;
      row[6] = -scale * brightness * host_term;
      row[7] = -scale;
      row[8] = 0.0;
    }
    if (J_inv_dist != nullptr) J_inv_dist[k] = w.dot(t_ji);
  }
  return counts;
}

}  // namespace

std::string ToString(PhotometricJacobians jacobians) {
  switch (jacobians) {
    case PhotometricJacobians::kAnalytic:
      return "analytic";
    case PhotometricJacobians::kAutodiff:
      return "autodiff";
  }
  return "unknown";
}

bool FromString(const std::string& name, PhotometricJacobians* jacobians) {
  return EnumFromName(
      name, {PhotometricJacobians::kAnalytic, PhotometricJacobians::kAutodiff},
      jacobians);
}

bool PhotometricOptions::Check(std::string* why) const {
  return CheckField(std::isfinite(huber_gamma) && huber_gamma > 0.0,
                    "huber_gamma", "a positive number of grey levels",
                    huber_gamma, why) &&
         CheckField(std::isfinite(target_margin_px) && target_margin_px >= 1.0,
                    "target_margin_px",
                    "at least 1 (bilinear interpolation needs one pixel)",
                    target_margin_px, why) &&
         CheckField(
             outlier_threshold == 0.0 || (std::isfinite(outlier_threshold) &&
                                          outlier_threshold >= huber_gamma),
             "outlier_threshold", "0 (off) or at least huber_gamma",
             outlier_threshold, why);
}

HostPatch MakeHostPatch(const Camera& camera, const Image& host_image,
                        const Eigen::Vector2d& uv_host) {
  HostPatch patch;
  for (int k = 0; k < kPatternSize; ++k) {
    const Vec2 uv = uv_host + Vec2(kPattern[k][0], kPattern[k][1]);
    Vec3 bearing;
    if (!host_image.InBounds(uv.x(), uv.y(), 0.0) ||
        !camera.Unproject(uv, &bearing)) {
      continue;
    }
    for (int c = 0; c < 3; ++c) {
      patch.bearing_host[k][c] = static_cast<float>(bearing[c]);
    }
    patch.intensity_host[k] = host_image.InterpolateIntensity(
        uv.x(), uv.y(), ImageInterpolation::kBilinear);
    patch.valid_mask |= static_cast<uint8_t>(1u << k);
  }
  return patch;
}

PhotometricTarget::PhotometricTarget(const Camera* camera, const Image* image,
                                     const PhotometricOptions& options,
                                     PhotometricStats* stats)
    : camera(camera),
      image(image),
      stats(stats),
      huber_gamma(options.huber_gamma),
      outlier_threshold(options.outlier_threshold > 0.0
                            ? options.outlier_threshold
                            : std::numeric_limits<double>::infinity()),
      outlier_cost(HuberNorm(options.outlier_threshold, options.huber_gamma)),
      interpolation(options.interpolation),
      inbounds_margin(options.target_margin_px - 1.0) {
  std::string why;
  if (!options.Check(&why)) {
    throw std::invalid_argument("PhotometricOptions: " + why);
  }
  if (camera == nullptr) {
    throw std::invalid_argument("photometric residual: null camera");
  }
}

PhotometricBlockData::PhotometricBlockData(const HostPatch* patch,
                                           const PhotometricTarget* target,
                                           double weight)
    : patch(patch), target(target), sqrt_weight(std::sqrt(weight)) {
  if (patch == nullptr || target == nullptr || target->image == nullptr) {
    throw std::invalid_argument(
        "photometric residual: host patch, target and target image must be "
        "non-null");
  }
  if (!(std::isfinite(weight) && weight > 0.0)) {
    throw std::invalid_argument(
        "photometric residual: weight must be positive, got " +
        std::to_string(weight));
  }
}

namespace photometric_internal {

void CountInvalid(PhotometricStats* stats, int num_out_of_image,
                  int num_behind_camera) {
  if (stats == nullptr) return;
  if (num_out_of_image > 0) {
    stats->num_out_of_image.fetch_add(num_out_of_image,
                                      std::memory_order_relaxed);
  }
  if (num_behind_camera > 0) {
    stats->num_behind_camera.fetch_add(num_behind_camera,
                                       std::memory_order_relaxed);
  }
}

}  // namespace photometric_internal

HostTargetPose::HostTargetPose(const double* host, const double* target) {
  const Eigen::Map<const Quat> rotation_i(host);
  const Eigen::Map<const Quat> rotation_j(target);
  t_i = Eigen::Map<const Vec3>(host + 4);
  t_j = Eigen::Map<const Vec3>(target + 4);
  R_ji = (rotation_j * rotation_i.conjugate()).toRotationMatrix();
  t_ji = t_j - R_ji * t_i;
  brightness = std::exp(target[7] - host[7]);
  b_i = host[8];
  b_j = target[8];
}

Eigen::Matrix<double, kFrameTangentSize, kFrameTangentSize>
HostTargetPose::HostFromTarget() const {
  Eigen::Matrix<double, kFrameTangentSize, kFrameTangentSize> M;
  M.setZero();
  M.block<3, 3>(0, 0) = -R_ji.transpose();
  M.block<3, 3>(3, 3) = -R_ji.transpose();
  M(6, 6) = -1.0;
  M(7, 7) = -brightness;
  return M;
}

PhotometricPixelCounts EvaluatePhotometricPatch(
    const HostPatch& patch, const PhotometricTarget& target, double sqrt_weight,
    const HostTargetPose& pose, double inv_dist, double* residuals,
    double* J_host, double* J_target, double* J_inv_dist) {
  return J_host != nullptr || J_target != nullptr || J_inv_dist != nullptr
             ? EvaluatePatch<true>(patch, target, sqrt_weight, pose, inv_dist,
                                   residuals, J_host, J_target, J_inv_dist)
             : EvaluatePatch<false>(patch, target, sqrt_weight, pose, inv_dist,
                                    residuals, nullptr, nullptr, nullptr);
}

void PrefetchPhotometricPatch(const HostPatch& patch,
                              const PhotometricTarget& target,
                              const HostTargetPose& pose, double inv_dist) {
  if (!(patch.valid_mask & (1u << kPatternCentre))) return;
  const float* f = patch.bearing_host[kPatternCentre];
  const Vec3 Y = pose.R_ji * Vec3(f[0], f[1], f[2]) + inv_dist * pose.t_ji;
  Vec2 uv;
  if (!target.camera->Project(Y.data(), uv.data())) return;
  // The pattern's reach in the host image (kPattern).
  constexpr int kPatternRadius = 2;
  target.image->Prefetch(uv.x(), uv.y(), kPatternRadius);
}

bool PhotometricCostFunction::Evaluate(double const* const* parameters,
                                       double* residuals,
                                       double** jacobians) const {
  const PhotometricPixelCounts counts = EvaluatePhotometricPatch(
      *data_.patch, *data_.target, data_.sqrt_weight,
      HostTargetPose(parameters[0], parameters[1]), parameters[2][0], residuals,
      jacobians != nullptr ? jacobians[0] : nullptr,
      jacobians != nullptr ? jacobians[1] : nullptr,
      jacobians != nullptr ? jacobians[2] : nullptr);
  photometric_internal::CountInvalid(
      data_.target->stats, counts.num_out_of_image, counts.num_behind_camera);
  return true;
}

ceres::CostFunction* PhotometricAutoDiffCost::Create(
    const HostPatch* patch, const PhotometricTarget* target, double weight) {
  return new ceres::AutoDiffCostFunction<PhotometricAutoDiffCost, kPatternSize,
                                         kFrameAmbientSize, kFrameAmbientSize,
                                         1>(
      new PhotometricAutoDiffCost(PhotometricBlockData(patch, target, weight)));
}

ceres::CostFunction* CreatePhotometricCostFunction(
    const HostPatch* patch, const PhotometricTarget* target, double weight,
    PhotometricJacobians jacobians) {
  switch (jacobians) {
    case PhotometricJacobians::kAnalytic:
      return new PhotometricCostFunction(patch, target, weight);
    case PhotometricJacobians::kAutodiff:
      return PhotometricAutoDiffCost::Create(patch, target, weight);
  }
  throw std::invalid_argument("unknown PhotometricJacobians value");
}

ceres::Manifold* CreateFrameManifold(PhotometricJacobians jacobians) {
  switch (jacobians) {
    case PhotometricJacobians::kAnalytic:
      return new FrameManifold;
    case PhotometricJacobians::kAutodiff:
      return new TrueFrameManifold;
  }
  throw std::invalid_argument("unknown PhotometricJacobians value");
}

PhotometricCostSummary EvaluatePhotometricCost(
    const Camera& camera, const std::vector<const Image*>& images,
    const std::vector<FrameParameters>& frames,
    const std::vector<HostPatch>& patches, const std::vector<double>& inv_dist,
    const std::vector<PhotometricObservation>& observations,
    const PhotometricOptions& options, int num_threads) {
  std::string why;
  if (!options.Check(&why)) {
    throw std::invalid_argument("PhotometricOptions: " + why);
  }
  if (images.size() != frames.size() || patches.size() != inv_dist.size() ||
      num_threads < 1) {
    throw std::invalid_argument(
        "EvaluatePhotometricCost: need images.size() == frames.size(), "
        "patches.size() == inv_dist.size() and num_threads >= 1");
  }
  const auto num_frames = static_cast<int64_t>(frames.size());
  const auto num_points = static_cast<int64_t>(patches.size());
  for (size_t n = 0; n < observations.size(); ++n) {
    const PhotometricObservation& obs = observations[n];
    if (obs.host < 0 || obs.host >= num_frames || obs.target < 0 ||
        obs.target >= num_frames || obs.point < 0 || obs.point >= num_points ||
        images[obs.target] == nullptr ||
        !(std::isfinite(obs.weight) && obs.weight > 0.0)) {
      throw std::invalid_argument(
          "EvaluatePhotometricCost: observation " + std::to_string(n) +
          " has an index out of range, no target image or a non-positive "
          "weight");
    }
  }

  std::vector<PhotometricTarget> targets;
  targets.reserve(images.size());
  for (const Image* image : images) {
    targets.emplace_back(&camera, image, options);
  }
  const size_t num_chunks =
      std::min<size_t>(static_cast<size_t>(num_threads),
                       std::max<size_t>(observations.size(), 1));
  std::vector<PhotometricCostSummary> partial(num_chunks);
  auto evaluate_chunk = [&](size_t chunk) {
    const size_t begin = observations.size() * chunk / num_chunks;
    const size_t end = observations.size() * (chunk + 1) / num_chunks;
    PhotometricCostSummary& sum = partial[chunk];
    double residuals[kPatternSize];
    for (size_t n = begin; n < end; ++n) {
      const PhotometricObservation& obs = observations[n];
      const PhotometricPixelCounts counts = EvaluatePhotometricPatch(
          patches[obs.point], targets[obs.target], std::sqrt(obs.weight),
          HostTargetPose(frames[obs.host].data(), frames[obs.target].data()),
          inv_dist[obs.point], residuals);
      for (double f : residuals) sum.cost += f * f;
      sum.num_valid += counts.num_valid;
      sum.num_out_of_image += counts.num_out_of_image;
      sum.num_behind_camera += counts.num_behind_camera;
    }
  };
  std::vector<std::thread> workers;
  for (size_t chunk = 1; chunk < num_chunks; ++chunk) {
    workers.emplace_back(evaluate_chunk, chunk);
  }
  evaluate_chunk(0);
  for (std::thread& worker : workers) worker.join();

  PhotometricCostSummary total;
  for (const PhotometricCostSummary& sum : partial) {
    total.cost += sum.cost;
    total.num_valid += sum.num_valid;
    total.num_out_of_image += sum.num_out_of_image;
    total.num_behind_camera += sum.num_behind_camera;
  }
  return total;
}

}  // namespace dpba
