#include "common/photometric/photometric_residual.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "common/photometric/frame_manifold.h"
#include "tests/support/cameras.h"
#include "tests/support/photometric_test_scene.h"

namespace dpba {
namespace {

using photometric_test::BlockEvaluation;
using photometric_test::EvaluateBlock;
using photometric_test::EvaluateResiduals;
using photometric_test::GetScene;
using photometric_test::kOutlierThreshold;
using photometric_test::MakeTargets;
using photometric_test::PerturbState;
using photometric_test::ReferenceProjection;
using photometric_test::Residuals;
using photometric_test::RowMajor8x9;
using photometric_test::RowRelativeError;
using photometric_test::Scene;
using photometric_test::Scientific;
using test_support::kCameraModels;
using RowMajor9x8 = Eigen::Matrix<double, 9, 8, Eigen::RowMajor>;

// Manifold arithmetic of the same rotation in two implementations.
constexpr double kManifoldTol = 1e-14;
// Analytic vs autodiff: same formula, different operation order (grey
// levels for residuals, relative to the row norm for Jacobians).
constexpr double kAutodiffResidualTol = 1e-9;
constexpr double kAutodiffJacobianRelTol = 1e-6;
// Analytic vs numeric differentiation of the geometry (p' through
// FrameManifold::Plus, steps of 1e-6) chained with the same interpolated
// image gradient, relative to the row norm: only the rounding of uv (~1e-13
// px over 1e-3 px differences) and O(h²) remain.
constexpr double kGeometryJacobianRelTol = 1e-6;
// Analytic vs central numeric differentiation of the whole residual over
// ~±0.5 px, relative to the row norm. The analytic path uses the
// interpolated central-difference gradient, the numeric one the slope of the
// bilinear interpolant; they differ by up to ~|I''| * 0.5 px, which on these
// textures (wavelength ~90-300 px, |I''| / max|I'| ~ 0.05 per px) is a few
// percent where the gradient is small. Measured over the 3 models: worst row
// 4.4e-2, median 2e-3 to 4e-3.
constexpr double kNumericJacobianRelTol = 8e-2;
constexpr double kNumericJacobianMedianRelTol = 8e-3;
// The same cost summed in different orders.
constexpr double kCostRelTol = 1e-10;
// At the ground-truth state of a rendered scene the residuals are only
// rendering and interpolation errors, in grey levels (RMS over pixels).
constexpr double kGroundTruthRmsResidual = 0.1;
// Float bearings reproject to the pattern pixels within this, in px.
constexpr double kBearingReprojectionTolPx = 2e-4;

TEST(FrameManifold, PlusMatchesProductManifoldWithHalfAngleTangent) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const FrameManifold frame_manifold;
  const TrueFrameManifold true_manifold;
  for (int trial = 0; trial < 20; ++trial) {
    const FrameParameters x =
        ToFrameParameters(SE3(ExpSO3(Vec3(unit(rng), unit(rng), unit(rng))),
                              Vec3(unit(rng), unit(rng), unit(rng))),
                          unit(rng), 10.0 * unit(rng));
    double delta[8];
    for (double& value : delta) value = 0.3 * unit(rng);
    double delta_ceres[8];
    std::copy(delta, delta + 8, delta_ceres);
    for (int c = 0; c < 3; ++c) delta_ceres[c] = 0.5 * delta[c];
    FrameParameters ours;
    FrameParameters ceres_plus;
    ASSERT_TRUE(frame_manifold.Plus(x.data(), delta, ours.data()));
    ASSERT_TRUE(true_manifold.Plus(x.data(), delta_ceres, ceres_plus.data()));
    for (int k = 0; k < 9; ++k) {
      EXPECT_NEAR(ours[k], ceres_plus[k], kManifoldTol);
    }
    // The rotation is applied on the left: R ← Exp(δω) R.
    const Quat expected =
        ExpSO3(Vec3(delta[0], delta[1], delta[2])) * CamFromWorld(x).rotation;
    EXPECT_NEAR(CamFromWorld(ours).rotation.angularDistance(expected), 0.0,
                kManifoldTol);

    double minus[8];
    ASSERT_TRUE(frame_manifold.Minus(ours.data(), x.data(), minus));
    for (int k = 0; k < 8; ++k) EXPECT_NEAR(minus[k], delta[k], 1e-12);
  }
}

TEST(FrameManifold, JacobiansSelectTheTangentColumns) {
  const FrameManifold manifold;
  const FrameParameters x = ToFrameParameters(
      SE3(ExpSO3(Vec3(0.3, -0.2, 0.1)), Vec3(1, 2, 3)), 0.1, 2.0);
  RowMajor9x8 plus;
  Eigen::Matrix<double, 8, 9, Eigen::RowMajor> minus;
  ASSERT_TRUE(manifold.PlusJacobian(x.data(), plus.data()));
  ASSERT_TRUE(manifold.MinusJacobian(x.data(), minus.data()));
  RowMajor9x8 expected_plus = RowMajor9x8::Zero();
  expected_plus.topRows<8>().setIdentity();
  EXPECT_EQ(plus, expected_plus);
  EXPECT_EQ(minus, expected_plus.transpose());
}

TEST(PhotometricBlockData, RejectsMissingDataAndBadWeights) {
  const Scene& scene = GetScene(CameraModel::kPinhole);
  const PhotometricOptions options;
  const PhotometricTarget target(&scene.camera, scene.image_ptrs[0], options);
  const PhotometricTarget no_image(&scene.camera, nullptr, options);
  const HostPatch* patch = &scene.patches[0];
  EXPECT_NO_THROW(PhotometricBlockData(patch, &target, 0.5));
  EXPECT_THROW(PhotometricBlockData(nullptr, &target, 1.0),
               std::invalid_argument);
  EXPECT_THROW(PhotometricBlockData(patch, &no_image, 1.0),
               std::invalid_argument);
  EXPECT_THROW(PhotometricBlockData(patch, &target, 0.0),
               std::invalid_argument);
  EXPECT_THROW(PhotometricTarget(nullptr, scene.image_ptrs[0], options),
               std::invalid_argument);
  PhotometricOptions bad = options;
  bad.target_margin_px = 0.5;
  EXPECT_THROW(PhotometricTarget(&scene.camera, scene.image_ptrs[0], bad),
               std::invalid_argument);
}

TEST(HostPatch, BearingsReprojectToPatternPixels) {
  for (CameraModel model : kCameraModels) {
    SCOPED_TRACE(ToString(model));
    const Scene& scene = GetScene(model);
    for (size_t q = 0; q < scene.patches.size(); q += 7) {
      const HostPatch& patch = scene.patches[q];
      ASSERT_EQ(patch.valid_mask, 0xff);
      for (int k = 0; k < kPatternSize; ++k) {
        const Vec3 bearing(patch.bearing_host[k][0], patch.bearing_host[k][1],
                           patch.bearing_host[k][2]);
        EXPECT_NEAR(bearing.norm(), 1.0, 1e-6);
        Vec2 uv;
        ASSERT_TRUE(scene.camera.Project(bearing, &uv));
        const Vec2 expected =
            scene.uv_host[q] + Vec2(kPattern[k][0], kPattern[k][1]);
        EXPECT_LT((uv - expected).norm(), kBearingReprojectionTolPx);
      }
    }
  }
}

TEST(HostPatch, PixelsOutsideTheHostImageAreInvalid) {
  const Scene& scene = GetScene(CameraModel::kPinhole);
  // At u = 1, the pattern pixels with du < 0 fall outside Interpolate's area.
  const HostPatch patch =
      MakeHostPatch(scene.camera, scene.images[0], Vec2(1.0, 100.0));
  for (int k = 0; k < kPatternSize; ++k) {
    EXPECT_EQ(static_cast<bool>(patch.valid_mask & (1u << k)),
              kPattern[k][0] >= 0)
        << "pattern pixel " << k;
  }
}

TEST(PhotometricCostFunction, GroundTruthResidualsAreSmall) {
  const PhotometricOptions options;
  for (CameraModel model : kCameraModels) {
    SCOPED_TRACE(ToString(model));
    const Scene& scene = GetScene(model);
    const PhotometricCostSummary truth = EvaluatePhotometricCost(
        scene.camera, scene.image_ptrs, scene.frames, scene.patches,
        scene.inv_dist, scene.observations, options);
    ASSERT_GT(truth.num_valid, 0);
    EXPECT_LT(std::sqrt(truth.cost / truth.num_valid), kGroundTruthRmsResidual);

    std::vector<FrameParameters> frames = scene.frames;
    std::vector<double> inv_dist = scene.inv_dist;
    PerturbState(5, &frames, &inv_dist);
    const PhotometricCostSummary perturbed = EvaluatePhotometricCost(
        scene.camera, scene.image_ptrs, frames, scene.patches, inv_dist,
        scene.observations, options);
    EXPECT_GT(perturbed.cost, 100.0 * truth.cost);
  }
}

// Observations of a perturbed scene whose whole pattern projects at least
// `border_px` inside the target image.
std::vector<PhotometricObservation> InsideObservations(
    const Scene& scene, const std::vector<FrameParameters>& frames,
    const std::vector<double>& inv_dist, double border_px) {
  std::vector<PhotometricObservation> inside;
  for (const PhotometricObservation& obs : scene.observations) {
    bool all_inside = true;
    for (int k = 0; k < kPatternSize; ++k) {
      Vec2 uv;
      all_inside = all_inside &&
                   ReferenceProjection(scene, frames[obs.host],
                                       frames[obs.target], inv_dist[obs.point],
                                       scene.patches[obs.point], k, &uv) &&
                   scene.camera.IsInImage(uv, border_px);
    }
    if (all_inside) inside.push_back(obs);
  }
  return inside;
}

// Row k of the Jacobian, [host tangent (8), target tangent (8), d].
Eigen::Matrix<double, 1, 17> TangentRow(const BlockEvaluation& evaluation,
                                        int k) {
  Eigen::Matrix<double, 1, 17> row;
  row << evaluation.J_host.row(k).head<8>(),
      evaluation.J_target.row(k).head<8>(), evaluation.J_inv_dist[k];
  return row;
}

// Central differences of the residuals of `cost`, columns as TangentRow's:
// the frames moved along their tangent by ±frame_steps[c], d by
// ±inv_dist_step.
Eigen::Matrix<double, 8, 17> CentralDifferenceJacobian(
    const PhotometricCostFunction& cost, const FrameParameters& host,
    const FrameParameters& target, double d, const double frame_steps[8],
    double inv_dist_step) {
  const FrameManifold manifold;
  Eigen::Matrix<double, 8, 17> numeric;
  for (int frame = 0; frame < 2; ++frame) {
    for (int c = 0; c < 8; ++c) {
      double delta[8] = {};
      FrameParameters plus;
      FrameParameters minus;
      const FrameParameters& x = frame == 0 ? host : target;
      delta[c] = frame_steps[c];
      manifold.Plus(x.data(), delta, plus.data());
      delta[c] = -frame_steps[c];
      manifold.Plus(x.data(), delta, minus.data());
      const Residuals r_plus = frame == 0
                                   ? EvaluateResiduals(cost, plus, target, d)
                                   : EvaluateResiduals(cost, host, plus, d);
      const Residuals r_minus = frame == 0
                                    ? EvaluateResiduals(cost, minus, target, d)
                                    : EvaluateResiduals(cost, host, minus, d);
      numeric.col(8 * frame + c) = (r_plus - r_minus) / (2.0 * frame_steps[c]);
    }
  }
  numeric.col(16) = (EvaluateResiduals(cost, host, target, d + inv_dist_step) -
                     EvaluateResiduals(cost, host, target, d - inv_dist_step)) /
                    (2.0 * inv_dist_step);
  return numeric;
}

TEST(PhotometricCostFunction, JacobianMatchesNumericGeometry) {
  const FrameManifold manifold;
  const double step = 1e-6;
  for (const ImageInterpolation interpolation :
       {ImageInterpolation::kDso, ImageInterpolation::kBilinear,
        ImageInterpolation::kBicubic})
    for (CameraModel model : kCameraModels) {
      SCOPED_TRACE(ToString(model) + " " + ToString(interpolation));
      PhotometricOptions options;
      options.interpolation = interpolation;
      const double gamma = options.huber_gamma;
      const Scene& scene = GetScene(model);
      std::vector<FrameParameters> frames = scene.frames;
      std::vector<double> inv_dist = scene.inv_dist;
      PerturbState(7, &frames, &inv_dist);
      const std::vector<PhotometricObservation> observations =
          InsideObservations(scene, frames, inv_dist, 5.0);
      ASSERT_GT(observations.size(), 100u);
      double worst = 0.0;
      for (const PhotometricObservation& obs : observations) {
        const HostPatch& patch = scene.patches[obs.point];
        const Image& image = scene.images[obs.target];
        const double weight = 0.7;
        const PhotometricTarget target(&scene.camera, &image, options);
        const PhotometricCostFunction cost(&patch, &target, weight);
        const BlockEvaluation analytic = EvaluateBlock(
            cost, frames[obs.host], frames[obs.target], inv_dist[obs.point]);
        // Variable v in 0..16 moved by +-step: the pattern's pixels, and the
        // residuals (for the affine columns, which do not move pixels).
        auto moved = [&](int v, double h, Vec2 uv[kPatternSize]) {
          FrameParameters host = frames[obs.host];
          FrameParameters target = frames[obs.target];
          double d = inv_dist[obs.point];
          if (v == 16) {
            d += h;
          } else {
            double delta[8] = {};
            delta[v % 8] = h;
            FrameParameters& x = v < 8 ? host : target;
            const FrameParameters base = x;
            manifold.Plus(base.data(), delta, x.data());
          }
          for (int k = 0; k < kPatternSize; ++k) {
            EXPECT_TRUE(
                ReferenceProjection(scene, host, target, d, patch, k, &uv[k]));
          }
          return EvaluateResiduals(cost, host, target, d);
        };
        Eigen::Matrix<double, 8, 17> numeric;
        for (int v = 0; v < 17; ++v) {
          Vec2 uv_plus[kPatternSize];
          Vec2 uv_minus[kPatternSize];
          const Residuals r_plus = moved(v, step, uv_plus);
          const Residuals r_minus = moved(v, -step, uv_minus);
          const bool affine = v % 8 == 6 || v % 8 == 7;
          for (int k = 0; k < kPatternSize; ++k) {
            if (affine && v != 16) {
              numeric(k, v) = (r_plus[k] - r_minus[k]) / (2.0 * step);
              continue;
            }
            // ∂f/∂p' = sqrt(w) s_k ∇I_j(p'), with s_k from the Huber branch.
            const Vec2 uv = 0.5 * (uv_plus[k] + uv_minus[k]);
            const Eigen::Vector3f I =
                image.Interpolate(uv.x(), uv.y(), interpolation);
            const double f = analytic.residuals[k] / std::sqrt(weight);
            const double s = std::abs(f) <= gamma ? 1.0 : gamma / std::abs(f);
            numeric(k, v) = std::sqrt(weight) * s *
                            Eigen::RowVector2d(I[1], I[2])
                                .dot((uv_plus[k] - uv_minus[k]) / (2.0 * step));
          }
        }
        for (int k = 0; k < kPatternSize; ++k) {
          worst = std::max(
              worst, RowRelativeError(TangentRow(analytic, k), numeric.row(k)));
        }
      }
      EXPECT_LT(worst, kGeometryJacobianRelTol);
      RecordProperty(
          ToString(model) + "_" + ToString(interpolation) + "_worst_rel_error",
          Scientific(worst));
    }
}

// With an interpolation whose gradient is the intensity's derivative, the
// Jacobian is the residuals' own: their central differences match it, the
// bicubic's everywhere, the bilinear's (whose derivative jumps where a step
// crosses a pixel row or column) at the median. DSO's gradient is off by
// more than twice the bound at the median (0.5 % on this smooth scene).
TEST(PhotometricCostFunction, JacobianIsTheResidualsDerivative) {
  // A fraction of a pixel of reprojection: float intensities round off
  // below it.
  const double step = 3e-4;
  const double steps[8] = {step, step, step, step, step, step, step, step};
  for (const ImageInterpolation interpolation :
       {ImageInterpolation::kDso, ImageInterpolation::kBilinear,
        ImageInterpolation::kBicubic}) {
    SCOPED_TRACE(ToString(interpolation));
    PhotometricOptions options;
    options.interpolation = interpolation;
    const Scene& scene = GetScene(CameraModel::kPinhole);
    std::vector<FrameParameters> frames = scene.frames;
    std::vector<double> inv_dist = scene.inv_dist;
    PerturbState(13, &frames, &inv_dist);
    std::vector<double> errors;
    for (const PhotometricObservation& obs :
         InsideObservations(scene, frames, inv_dist, 5.0)) {
      const PhotometricTarget target_data(
          &scene.camera, scene.image_ptrs[obs.target], options);
      const PhotometricCostFunction cost(&scene.patches[obs.point],
                                         &target_data, 1.0);
      const FrameParameters& host = frames[obs.host];
      const FrameParameters& target = frames[obs.target];
      const double d = inv_dist[obs.point];
      const BlockEvaluation analytic = EvaluateBlock(cost, host, target, d);
      const Eigen::Matrix<double, 8, 17> numeric =
          CentralDifferenceJacobian(cost, host, target, d, steps, step);
      for (int k = 0; k < kPatternSize; ++k) {
        if (analytic.residuals[k] == 0.0) continue;  // invalid pixel
        errors.push_back(
            RowRelativeError(TangentRow(analytic, k), numeric.row(k)));
      }
    }
    ASSERT_GT(errors.size(), 200u);
    std::sort(errors.begin(), errors.end());
    const double median = errors[errors.size() / 2];
    if (interpolation == ImageInterpolation::kDso) {
      EXPECT_GT(median, 2e-3);
    } else {
      EXPECT_LT(median, 1e-3);
    }
    if (interpolation == ImageInterpolation::kBicubic) {
      EXPECT_LT(errors.back(), 2e-2);
    }
    RecordProperty(ToString(interpolation) + "_worst_rel_error",
                   Scientific(errors.back()));
  }
}

TEST(PhotometricCostFunction, JacobianMatchesNumericDifferentiation) {
  const PhotometricOptions options;
  // Steps: ~0.5 px of reprojection for pose and inverse distance.
  const double steps[8] = {1e-3, 1e-3, 1e-3, 5e-3, 5e-3, 5e-3, 1e-3, 1e-2};
  const double inv_dist_step = 3e-3;
  for (CameraModel model : kCameraModels) {
    SCOPED_TRACE(ToString(model));
    const Scene& scene = GetScene(model);
    std::vector<FrameParameters> frames = scene.frames;
    std::vector<double> inv_dist = scene.inv_dist;
    PerturbState(11, &frames, &inv_dist);
    std::vector<double> errors;
    int num_huber = 0;
    int num_quadratic = 0;
    for (const PhotometricObservation& obs :
         InsideObservations(scene, frames, inv_dist, 10.0)) {
      const HostPatch& patch = scene.patches[obs.point];
      const FrameParameters& host = frames[obs.host];
      const FrameParameters& target = frames[obs.target];
      const double d = inv_dist[obs.point];
      const PhotometricTarget target_data(
          &scene.camera, scene.image_ptrs[obs.target], options);
      const PhotometricCostFunction cost(&patch, &target_data, 1.0);
      const BlockEvaluation analytic = EvaluateBlock(cost, host, target, d);
      for (int k = 0; k < kPatternSize; ++k) {
        ++(std::abs(analytic.residuals[k]) > options.huber_gamma
               ? num_huber
               : num_quadratic);
      }
      const Eigen::Matrix<double, 8, 17> numeric = CentralDifferenceJacobian(
          cost, host, target, d, steps, inv_dist_step);
      EXPECT_TRUE(analytic.J_host.col(8).isZero());
      EXPECT_TRUE(analytic.J_target.col(8).isZero());
      for (int k = 0; k < kPatternSize; ++k) {
        errors.push_back(
            RowRelativeError(TangentRow(analytic, k), numeric.row(k)));
      }
    }
    ASSERT_GT(errors.size(), 200u);
    EXPECT_GT(num_huber, 20);
    EXPECT_GT(num_quadratic, 20);
    std::sort(errors.begin(), errors.end());
    EXPECT_LT(errors.back(), kNumericJacobianRelTol);
    EXPECT_LT(errors[errors.size() / 2], kNumericJacobianMedianRelTol);
    RecordProperty(ToString(model) + "_worst_rel_error",
                   Scientific(errors.back()));
  }
}

// Autodiff frame Jacobians, ambient 8x9, to FrameManifold's tangent.
Eigen::Matrix<double, 8, 8> AutodiffToTangent(const RowMajor8x9& J_ambient,
                                              const FrameParameters& x) {
  const TrueFrameManifold manifold;
  RowMajor9x8 plus_jacobian;
  manifold.PlusJacobian(x.data(), plus_jacobian.data());
  Eigen::Matrix<double, 8, 8> J = J_ambient * plus_jacobian;
  J.leftCols<3>() *= 0.5;  // Ceres' quaternion tangent is δω / 2
  return J;
}

TEST(PhotometricCostFunction, MatchesAutoDiff) {
  for (const double outlier_threshold : {0.0, kOutlierThreshold})
    for (CameraModel model : kCameraModels) {
      SCOPED_TRACE(ToString(model) + ", outlier threshold " +
                   std::to_string(outlier_threshold));
      PhotometricOptions options;
      options.outlier_threshold = outlier_threshold;
      const Scene& scene = GetScene(model);
      std::vector<FrameParameters> frames = scene.frames;
      std::vector<double> inv_dist = scene.inv_dist;
      PerturbState(13, &frames, &inv_dist);
      int num_valid_rows = 0;
      for (const PhotometricObservation& obs : scene.observations) {
        const double weight = 0.5;
        const PhotometricTarget target_data(
            &scene.camera, scene.image_ptrs[obs.target], options);
        const PhotometricCostFunction analytic_cost(&scene.patches[obs.point],
                                                    &target_data, weight);
        const std::unique_ptr<ceres::CostFunction> autodiff_cost(
            PhotometricAutoDiffCost::Create(&scene.patches[obs.point],
                                            &target_data, weight));
        const FrameParameters& host = frames[obs.host];
        const FrameParameters& target = frames[obs.target];
        const double d = inv_dist[obs.point];
        const BlockEvaluation analytic =
            EvaluateBlock(analytic_cost, host, target, d);
        const BlockEvaluation autodiff =
            EvaluateBlock(*autodiff_cost, host, target, d);
        const Eigen::Matrix<double, 8, 8> J_host =
            AutodiffToTangent(autodiff.J_host, host);
        const Eigen::Matrix<double, 8, 8> J_target =
            AutodiffToTangent(autodiff.J_target, target);
        for (int k = 0; k < kPatternSize; ++k) {
          EXPECT_NEAR(analytic.residuals[k], autodiff.residuals[k],
                      kAutodiffResidualTol);
          const Eigen::RowVectorXd row_analytic = TangentRow(analytic, k);
          Eigen::RowVectorXd row_autodiff(17);
          row_autodiff << J_host.row(k), J_target.row(k),
              autodiff.J_inv_dist[k];
          if (row_autodiff.isZero()) {
            EXPECT_TRUE(row_analytic.isZero());
            continue;
          }
          ++num_valid_rows;
          EXPECT_LT(RowRelativeError(row_analytic, row_autodiff),
                    kAutodiffJacobianRelTol);
        }
        // Without Jacobians both take their plain double paths.
        EXPECT_LT((EvaluateResiduals(analytic_cost, host, target, d) -
                   EvaluateResiduals(*autodiff_cost, host, target, d))
                      .lpNorm<Eigen::Infinity>(),
                  kAutodiffResidualTol);
      }
      EXPECT_GT(num_valid_rows, 500);
    }
}

// Beyond the outlier threshold a pixel's residual is the constant
// sign(r) sqrt(w ρ(τ)) with a zero Jacobian row; within it the block is the
// plain Huber one, residual and Jacobian.
TEST(PhotometricCostFunction, OutlierThresholdCapsPixelsBeyondIt) {
  const PhotometricOptions huber;
  PhotometricOptions capped = huber;
  capped.outlier_threshold = kOutlierThreshold;
  const double weight = 0.5;
  const double capped_f =
      std::sqrt(weight * HuberNorm(kOutlierThreshold, huber.huber_gamma));
  for (CameraModel model : kCameraModels) {
    SCOPED_TRACE(ToString(model));
    const Scene& scene = GetScene(model);
    std::vector<FrameParameters> frames = scene.frames;
    std::vector<double> inv_dist = scene.inv_dist;
    PerturbState(13, &frames, &inv_dist);
    int num_capped = 0;
    int num_kept = 0;
    for (const PhotometricObservation& obs : scene.observations) {
      const PhotometricTarget huber_target(&scene.camera,
                                           scene.image_ptrs[obs.target], huber);
      const PhotometricTarget capped_target(
          &scene.camera, scene.image_ptrs[obs.target], capped);
      const HostPatch& patch = scene.patches[obs.point];
      const PhotometricCostFunction huber_cost(&patch, &huber_target, weight);
      const PhotometricCostFunction capped_cost(&patch, &capped_target, weight);
      const std::unique_ptr<ceres::CostFunction> capped_autodiff(
          PhotometricAutoDiffCost::Create(&patch, &capped_target, weight));
      const FrameParameters& host = frames[obs.host];
      const FrameParameters& target = frames[obs.target];
      const double d = inv_dist[obs.point];
      const BlockEvaluation plain = EvaluateBlock(huber_cost, host, target, d);
      const BlockEvaluation cut = EvaluateBlock(capped_cost, host, target, d);
      const BlockEvaluation cut_autodiff =
          EvaluateBlock(*capped_autodiff, host, target, d);
      for (int k = 0; k < kPatternSize; ++k) {
        // |f| grows with |r|: |r| > τ exactly when |f| > sqrt(w ρ(τ)).
        if (std::abs(plain.residuals[k]) > capped_f) {
          ++num_capped;
          EXPECT_DOUBLE_EQ(cut.residuals[k],
                           std::copysign(capped_f, plain.residuals[k]));
          EXPECT_DOUBLE_EQ(cut_autodiff.residuals[k], cut.residuals[k]);
          EXPECT_TRUE(cut.J_host.row(k).isZero());
          EXPECT_TRUE(cut.J_target.row(k).isZero());
          EXPECT_EQ(cut.J_inv_dist[k], 0.0);
          EXPECT_TRUE(cut_autodiff.J_host.row(k).isZero());
          EXPECT_TRUE(cut_autodiff.J_target.row(k).isZero());
          EXPECT_EQ(cut_autodiff.J_inv_dist[k], 0.0);
        } else {
          num_kept += plain.residuals[k] != 0.0;
          EXPECT_EQ(cut.residuals[k], plain.residuals[k]);
          EXPECT_EQ(cut.J_host.row(k), plain.J_host.row(k));
          EXPECT_EQ(cut.J_target.row(k), plain.J_target.row(k));
          EXPECT_EQ(cut.J_inv_dist[k], plain.J_inv_dist[k]);
        }
      }
    }
    EXPECT_GT(num_capped, 50);
    EXPECT_GT(num_kept, 50);
  }
}

TEST(PhotometricCostFunction, InvalidPixelsAreZeroAndCounted) {
  const PhotometricOptions options;
  for (CameraModel model : kCameraModels) {
    SCOPED_TRACE(ToString(model));
    const Scene& scene = GetScene(model);
    std::mt19937 rng(23);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    int64_t expected_out = 0;
    int64_t expected_behind = 0;
    int64_t num_valid = 0;
    PhotometricStats analytic_stats;
    PhotometricStats autodiff_stats;
    for (size_t n = 0; n < scene.observations.size(); n += 3) {
      const PhotometricObservation& obs = scene.observations[n];
      // Targets turned by up to 180 degrees: in view, partly out of the
      // image, or behind the camera.
      FrameParameters target = scene.frames[obs.target];
      const Vec3 turn(0.2 * unit(rng), 3.14 * unit(rng), 0.0);
      const SE3 turned = SE3(ExpSO3(turn), Vec3::Zero()) * CamFromWorld(target);
      target = ToFrameParameters(turned, target[7], target[8]);
      const FrameParameters& host = scene.frames[obs.host];
      const double d = scene.inv_dist[obs.point];
      const HostPatch& patch = scene.patches[obs.point];
      const PhotometricTarget analytic_target(&scene.camera,
                                              scene.image_ptrs[obs.target],
                                              options, &analytic_stats);
      const PhotometricTarget autodiff_target(&scene.camera,
                                              scene.image_ptrs[obs.target],
                                              options, &autodiff_stats);
      const PhotometricCostFunction analytic_cost(&patch, &analytic_target,
                                                  1.0);
      const std::unique_ptr<ceres::CostFunction> autodiff_cost(
          PhotometricAutoDiffCost::Create(&patch, &autodiff_target, 1.0));
      const BlockEvaluation analytic =
          EvaluateBlock(analytic_cost, host, target, d);
      const BlockEvaluation autodiff =
          EvaluateBlock(*autodiff_cost, host, target, d);
      for (int k = 0; k < kPatternSize; ++k) {
        Vec2 uv;
        const bool projects =
            ReferenceProjection(scene, host, target, d, patch, k, &uv);
        const bool valid =
            projects && scene.camera.IsInImage(uv, options.target_margin_px);
        expected_behind += !projects;
        expected_out += projects && !valid;
        num_valid += valid;
        if (valid) continue;
        EXPECT_EQ(analytic.residuals[k], 0.0);
        EXPECT_TRUE(analytic.J_host.row(k).isZero());
        EXPECT_TRUE(analytic.J_target.row(k).isZero());
        EXPECT_EQ(analytic.J_inv_dist[k], 0.0);
        EXPECT_EQ(autodiff.residuals[k], 0.0);
        EXPECT_TRUE(autodiff.J_host.row(k).isZero());
        EXPECT_TRUE(autodiff.J_target.row(k).isZero());
        EXPECT_EQ(autodiff.J_inv_dist[k], 0.0);
      }
    }
    EXPECT_GT(expected_out, 50);
    EXPECT_GT(expected_behind, 50);
    EXPECT_GT(num_valid, 50);
    EXPECT_EQ(analytic_stats.num_out_of_image.load(), expected_out);
    EXPECT_EQ(analytic_stats.num_behind_camera.load(), expected_behind);
    EXPECT_EQ(autodiff_stats.num_out_of_image.load(), expected_out);
    EXPECT_EQ(autodiff_stats.num_behind_camera.load(), expected_behind);
  }
}

TEST(PhotometricCostFunction, ResidualOnlyEqualsJacobianPath) {
  const PhotometricOptions options;
  for (CameraModel model : kCameraModels) {
    SCOPED_TRACE(ToString(model));
    const Scene& scene = GetScene(model);
    std::vector<FrameParameters> frames = scene.frames;
    std::vector<double> inv_dist = scene.inv_dist;
    PerturbState(37, &frames, &inv_dist);
    const std::vector<PhotometricTarget> targets = MakeTargets(scene, options);
    double cost = 0.0;
    for (const PhotometricObservation& obs : scene.observations) {
      const PhotometricCostFunction block(&scene.patches[obs.point],
                                          &targets[obs.target], obs.weight);
      const FrameParameters& host = frames[obs.host];
      const FrameParameters& target = frames[obs.target];
      const double d = inv_dist[obs.point];
      const Residuals with_jacobians =
          EvaluateBlock(block, host, target, d).residuals;
      EXPECT_EQ(EvaluateResiduals(block, host, target, d), with_jacobians);
      for (double f : with_jacobians) cost += f * f;
    }
    EXPECT_EQ(EvaluatePhotometricCost(scene.camera, scene.image_ptrs, frames,
                                      scene.patches, inv_dist,
                                      scene.observations, options, 1)
                  .cost,
              cost);
  }
}

TEST(PhotometricCostFunction, LevenbergMarquardtLowersCostWithBothJacobians) {
  const Scene& scene = GetScene(CameraModel::kRadTan);
  std::vector<double> final_costs;
  for (PhotometricJacobians jacobians :
       {PhotometricJacobians::kAnalytic, PhotometricJacobians::kAutodiff}) {
    SCOPED_TRACE(ToString(jacobians));
    PhotometricOptions options;
    options.jacobians = jacobians;
    std::vector<FrameParameters> frames = scene.frames;
    std::vector<double> inv_dist = scene.inv_dist;
    PerturbState(43, &frames, &inv_dist);
    const double initial =
        EvaluatePhotometricCost(scene.camera, scene.image_ptrs, frames,
                                scene.patches, inv_dist, scene.observations,
                                options)
            .cost;
    const std::vector<PhotometricTarget> targets = MakeTargets(scene, options);
    ceres::Problem problem;
    ceres::Manifold* manifold = CreateFrameManifold(jacobians);
    for (FrameParameters& frame : frames) {
      problem.AddParameterBlock(frame.data(), kFrameAmbientSize, manifold);
    }
    for (const PhotometricObservation& obs : scene.observations) {
      problem.AddResidualBlock(
          CreatePhotometricCostFunction(&scene.patches[obs.point],
                                        &targets[obs.target], 1.0, jacobians),
          nullptr, frames[obs.host].data(), frames[obs.target].data(),
          &inv_dist[obs.point]);
      problem.SetParameterLowerBound(&inv_dist[obs.point], 0, 1e-6);
    }
    // Fix the gauge (the central solver leaves it to LM damping).
    problem.SetParameterBlockConstant(frames[0].data());
    ceres::Solver::Options solver_options;
    solver_options.linear_solver_type = ceres::SPARSE_SCHUR;
    solver_options.max_num_iterations = 15;
    ceres::Solver::Summary summary;
    ceres::Solve(solver_options, &problem, &summary);
    const double final_cost =
        EvaluatePhotometricCost(scene.camera, scene.image_ptrs, frames,
                                scene.patches, inv_dist, scene.observations,
                                options)
            .cost;
    EXPECT_NEAR(final_cost, 2.0 * summary.final_cost, kCostRelTol * final_cost);
    EXPECT_LT(final_cost, 0.05 * initial);
    final_costs.push_back(final_cost);
  }
  EXPECT_NEAR(final_costs[0], final_costs[1], 0.05 * final_costs[0]);
}

}  // namespace
}  // namespace dpba
