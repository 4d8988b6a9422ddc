#include "tests/support/photometric_test_scene.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "tests/support/cameras.h"
#include "tests/support/sphere_scene.h"

namespace dpba {
namespace photometric_test {
namespace {

constexpr double kSphereRadius = 6.0;  // m, textured sphere around the rig
constexpr int kImageBorderPx = 12;     // host pixels are kept this far inside

// Smooth texture on the world sphere, grey levels 128 +- 75.
double Texture(const Vec3& x_world) {
  return 128.0 + 30.0 * std::sin(3.1 * x_world.x() + 1.3 * x_world.y() + 0.3) +
         25.0 * std::sin(-1.7 * x_world.y() + 4.2 * x_world.z() + 1.1) +
         20.0 * std::sin(2.3 * x_world.x() - 3.9 * x_world.z() + 2.0);
}

// The sphere seen by a frame, as 16-bit grey to keep the quantisation far
// below the residual scale.
Image Render(const Camera& camera, const FrameParameters& frame) {
  return test_support::RenderSphere(camera, frame, kSphereRadius, Texture,
                                    test_support::PixelDepth::k16Bit);
}

// kNumFrames frames near the sphere's centre, each hosting kPointsPerFrame
// points seen in all other frames.
std::unique_ptr<Scene> MakeScene(CameraModel model, unsigned seed) {
  auto scene = std::make_unique<Scene>();
  scene->camera = test_support::MakeCamera(model);
  const Camera& camera = scene->camera;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  auto random_vec = [&](double scale) {
    return Vec3(scale * unit(rng), scale * unit(rng), scale * unit(rng));
  };
  for (int i = 0; i < kNumFrames; ++i) {
    const SE3 world_from_cam(ExpSO3(random_vec(0.15)), random_vec(0.3));
    scene->frames.push_back(ToFrameParameters(
        world_from_cam.Inverse(), 0.1 * unit(rng), 5.0 * unit(rng)));
    scene->images.push_back(Render(camera, scene->frames.back()));
  }
  for (const Image& image : scene->images) scene->image_ptrs.push_back(&image);
  std::uniform_real_distribution<double> u_host(
      kImageBorderPx, camera.width() - kImageBorderPx);
  std::uniform_real_distribution<double> v_host(
      kImageBorderPx, camera.height() - kImageBorderPx);
  for (int i = 0; i < kNumFrames; ++i) {
    const SE3 world_from_cam = CamFromWorld(scene->frames[i]).Inverse();
    for (int n = 0; n < kPointsPerFrame; ++n) {
      const Vec2 uv(std::round(u_host(rng)), std::round(v_host(rng)));
      Vec3 bearing;
      if (!camera.Unproject(uv, &bearing)) continue;
      const double distance = test_support::RayToSphere(
          world_from_cam.translation, world_from_cam.rotation * bearing,
          kSphereRadius);
      const int64_t point = static_cast<int64_t>(scene->patches.size());
      scene->uv_host.push_back(uv);
      scene->patches.push_back(MakeHostPatch(camera, scene->images[i], uv));
      scene->inv_dist.push_back(1.0 / distance);
      for (int j = 0; j < kNumFrames; ++j) {
        if (j != i) scene->observations.push_back({i, point, j, 1.0});
      }
    }
  }
  return scene;
}

}  // namespace

const Scene& GetScene(CameraModel model) {
  static std::unique_ptr<Scene> scenes[3];
  std::unique_ptr<Scene>& scene = scenes[static_cast<int>(model)];
  if (!scene) scene = MakeScene(model, 17 + static_cast<unsigned>(model));
  return *scene;
}

std::vector<PhotometricTarget> MakeTargets(const Scene& scene,
                                           const PhotometricOptions& options) {
  std::vector<PhotometricTarget> targets;
  for (const Image* image : scene.image_ptrs) {
    targets.emplace_back(&scene.camera, image, options);
  }
  return targets;
}

void PerturbState(unsigned seed, std::vector<FrameParameters>* frames,
                  std::vector<double>* inv_dist) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const FrameManifold manifold;
  for (FrameParameters& frame : *frames) {
    double delta[8];
    for (int c = 0; c < 3; ++c) delta[c] = 0.002 * normal(rng);
    for (int c = 3; c < 6; ++c) delta[c] = 0.005 * normal(rng);
    delta[6] = 0.02 * normal(rng);
    delta[7] = 4.0 * normal(rng);
    FrameParameters moved;
    manifold.Plus(frame.data(), delta, moved.data());
    frame = moved;
  }
  for (double& d : *inv_dist) d *= 1.0 + 0.03 * normal(rng);
}

BlockEvaluation EvaluateBlock(const ceres::CostFunction& cost,
                              const FrameParameters& host,
                              const FrameParameters& target, double inv_dist) {
  BlockEvaluation out;
  const double* parameters[3] = {host.data(), target.data(), &inv_dist};
  double* jacobians[3] = {out.J_host.data(), out.J_target.data(),
                          out.J_inv_dist.data()};
  EXPECT_TRUE(cost.Evaluate(parameters, out.residuals.data(), jacobians));
  return out;
}

Residuals EvaluateResiduals(const ceres::CostFunction& cost,
                            const FrameParameters& host,
                            const FrameParameters& target, double inv_dist) {
  Residuals residuals;
  const double* parameters[3] = {host.data(), target.data(), &inv_dist};
  EXPECT_TRUE(cost.Evaluate(parameters, residuals.data(), nullptr));
  return residuals;
}

bool ReferenceProjection(const Scene& scene, const FrameParameters& host,
                         const FrameParameters& target, double inv_dist,
                         const HostPatch& patch, int k, Vec2* uv) {
  const Vec3 bearing(patch.bearing_host[k][0], patch.bearing_host[k][1],
                     patch.bearing_host[k][2]);
  const Vec3 x_target = CamFromWorld(target) *
                        (CamFromWorld(host).Inverse() * (bearing / inv_dist));
  return scene.camera.Project(x_target, uv);
}

std::string Scientific(double value) {
  std::ostringstream text;
  text << std::scientific << std::setprecision(2) << value;
  return text.str();
}

double RowRelativeError(const Eigen::RowVectorXd& a,
                        const Eigen::RowVectorXd& b) {
  return (a - b).norm() / std::max(b.norm(), 1e-12);
}

}  // namespace photometric_test
}  // namespace dpba
