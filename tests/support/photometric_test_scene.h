// A rendered test scene for the photometric residual tests: a textured
// sphere around a few frames, rendered with the brightness model of eq. (2)
// for each camera model, with host patches and all-pairs observations, and
// helpers to evaluate cost functions and to project pattern pixels by plain
// SE(3) algebra.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <ceres/cost_function.h>
#include <Eigen/Core>

#include "common/geometry/camera.h"
#include "common/geometry/geometry.h"
#include "common/geometry/image.h"
#include "common/photometric/frame_manifold.h"
#include "common/photometric/photometric_residual.h"

namespace dpba {
namespace photometric_test {

using RowMajor8x9 = Eigen::Matrix<double, 8, 9, Eigen::RowMajor>;
using Residuals = Eigen::Matrix<double, 8, 1>;

constexpr int kNumFrames = 4;
constexpr int kPointsPerFrame = 30;
// A photometric.outlier_threshold just above the default Huber γ = 5, below
// many residuals of the perturbed scenes (PerturbState).
constexpr double kOutlierThreshold = 6.0;

struct Scene {
  Camera camera;
  std::vector<FrameParameters> frames;  // ground truth
  std::vector<Image> images;
  std::vector<const Image*> image_ptrs;
  std::vector<Vec2> uv_host;
  std::vector<HostPatch> patches;
  std::vector<double> inv_dist;  // ground truth
  std::vector<PhotometricObservation> observations;
};

// kNumFrames frames near the sphere's centre, each hosting kPointsPerFrame
// points seen in all other frames; built once per camera model (rendering
// dominates the test time).
const Scene& GetScene(CameraModel model);

// One target per scene frame.
std::vector<PhotometricTarget> MakeTargets(const Scene& scene,
                                           const PhotometricOptions& options);

// The scene's state moved by about a pixel of reprojection, with brightness
// offsets that put some residuals beyond the Huber threshold.
void PerturbState(unsigned seed, std::vector<FrameParameters>* frames,
                  std::vector<double>* inv_dist);

struct BlockEvaluation {
  Residuals residuals;
  RowMajor8x9 J_host;
  RowMajor8x9 J_target;
  Residuals J_inv_dist;
};

// One block's residuals with (EvaluateBlock) or without Jacobians.
BlockEvaluation EvaluateBlock(const ceres::CostFunction& cost,
                              const FrameParameters& host,
                              const FrameParameters& target, double inv_dist);
Residuals EvaluateResiduals(const ceres::CostFunction& cost,
                            const FrameParameters& host,
                            const FrameParameters& target, double inv_dist);

// Pattern pixel k of an observation projected by plain SE(3) algebra,
// independently of the cost functions: T_j T_i⁻¹ (f_k / d).
bool ReferenceProjection(const Scene& scene, const FrameParameters& host,
                         const FrameParameters& target, double inv_dist,
                         const HostPatch& patch, int k, Vec2* uv);

// value in scientific notation with 2 decimals (test properties).
std::string Scientific(double value);
// |a - b| / |b| (|b| floored at 1e-12).
double RowRelativeError(const Eigen::RowVectorXd& a,
                        const Eigen::RowVectorXd& b);

}  // namespace photometric_test
}  // namespace dpba
