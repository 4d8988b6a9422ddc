// Throughput of the photometric residual blocks (eq. 2-3): analytic vs
// autodiff Jacobians, with and without Jacobians, per block Evaluate; then
// one Ceres LM run (SPARSE_SCHUR, 1 thread) on a smaller problem with each.
// Writes one JSON object to stdout.
//
// Usage: dpba_bench_residual [--observations N] [--lm_observations M]
//                            [--repeats R] [--seed S]
// Exit codes: 0 success, 1 a failed run, 2 bad command line.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <ceres/ceres.h>

#include "bench/cost_function_pass.h"
#include "common/photometric/frame_manifold.h"
#include "common/photometric/photometric_residual.h"
#include "common/util/cli.h"
#include "common/util/memory.h"
#include "tests/support/cameras.h"
#include "tests/support/sphere_scene.h"

namespace dpba {
namespace {

struct BenchOptions {
  int64_t observations = 200000;
  int64_t lm_observations = 20000;
  int repeats = 5;
  unsigned seed = 1;
};

constexpr int kNumFrames = 20;
constexpr int kTargetsPerPoint = 5;
constexpr double kSphereRadius = 5.0;  // m, textured sphere around the path

// A texture with structure from ~8 to ~300 px at the sphere's distance, as
// real images have; random wave vectors from the seed.
class Texture {
 public:
  explicit Texture(unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    std::uniform_real_distribution<double> phase(0.0, 6.283185307179586);
    for (int n = 0; n < kNumWaves; ++n) {
      // |k| from 1 to 40 rad/m, log-uniform; amplitude ~ 1/sqrt(|k|).
      const double magnitude = std::exp(std::log(40.0) * (n + 0.5) / kNumWaves);
      Vec3 direction(unit(rng), unit(rng), unit(rng));
      waves_[n] = magnitude * direction.normalized();
      phases_[n] = phase(rng);
      amplitudes_[n] = 45.0 / std::sqrt(magnitude);
    }
  }
  double operator()(const Vec3& x) const {
    double value = 128.0;
    for (int n = 0; n < kNumWaves; ++n) {
      value += amplitudes_[n] * std::sin(waves_[n].dot(x) + phases_[n]);
    }
    return value;
  }

 private:
  static constexpr int kNumWaves = 12;
  Vec3 waves_[kNumWaves];
  double phases_[kNumWaves];
  double amplitudes_[kNumWaves];
};

struct Scene {
  Camera camera;
  std::vector<FrameParameters> frames;  // perturbed state
  std::vector<Image> images;
  std::vector<HostPatch> patches;
  std::vector<double> inv_dist;  // perturbed state
  std::vector<PhotometricObservation> observations;
};

// Frames along a 1 m arc looking outwards; points hosted in every frame,
// listed host by host as in a map, each seen by the next kTargetsPerPoint
// frames (the previous ones at the end). The state is then
// perturbed by ~1 px of reprojection, as after a good odometry.
Scene MakeScene(const BenchOptions& options) {
  Scene scene;
  scene.camera = test_support::MakeCamera(CameraModel::kRadTan);
  std::mt19937 rng(options.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> u_host(8.0, scene.camera.width() - 8);
  std::uniform_real_distribution<double> v_host(8.0, scene.camera.height() - 8);
  const Texture texture(options.seed + 1);
  for (int i = 0; i < kNumFrames; ++i) {
    const double s = static_cast<double>(i) / kNumFrames;
    const SE3 world_from_cam(
        ExpSO3(Vec3(0.05 * std::sin(6.0 * s), 0.6 * s, 0.0)),
        Vec3(1.0 * s, 0.1 * std::sin(3.0 * s), 0.2 * s));
    scene.frames.push_back(ToFrameParameters(
        world_from_cam.Inverse(), 0.1 * normal(rng), 3.0 * normal(rng)));
    scene.images.push_back(test_support::RenderSphere(
        scene.camera, scene.frames.back(), kSphereRadius, texture,
        test_support::PixelDepth::k8Bit));
  }
  const int64_t num_points =
      (options.observations + kTargetsPerPoint - 1) / kTargetsPerPoint;
  for (int64_t q = 0; q < num_points; ++q) {
    const int host = static_cast<int>(q * kNumFrames / num_points);
    const Vec2 uv(std::round(u_host(rng)), std::round(v_host(rng)));
    Vec3 bearing;
    if (!scene.camera.Unproject(uv, &bearing)) continue;
    const SE3 world_from_cam = CamFromWorld(scene.frames[host]).Inverse();
    const double distance = test_support::RayToSphere(
        world_from_cam.translation, world_from_cam.rotation * bearing,
        kSphereRadius);
    const int64_t point = static_cast<int64_t>(scene.patches.size());
    scene.patches.push_back(
        MakeHostPatch(scene.camera, scene.images[host], uv));
    scene.inv_dist.push_back((1.0 / distance) * (1.0 + 0.02 * normal(rng)));
    for (int n = 1; n <= kTargetsPerPoint; ++n) {
      if (static_cast<int64_t>(scene.observations.size()) ==
          options.observations) {
        break;
      }
      const int target = host + n < kNumFrames ? host + n : host - n;
      scene.observations.push_back({host, point, target, 1.0});
    }
  }
  const FrameManifold manifold;
  for (FrameParameters& frame : scene.frames) {
    const double delta[8] = {0.001 * normal(rng), 0.001 * normal(rng),
                             0.001 * normal(rng), 0.003 * normal(rng),
                             0.003 * normal(rng), 0.003 * normal(rng),
                             0.01 * normal(rng),  1.0 * normal(rng)};
    const FrameParameters base = frame;
    manifold.Plus(base.data(), delta, frame.data());
  }
  return scene;
}

std::vector<PhotometricTarget> MakeTargets(const Scene& scene) {
  std::vector<PhotometricTarget> targets;
  for (const Image& image : scene.images) {
    targets.emplace_back(&scene.camera, &image, PhotometricOptions());
  }
  return targets;
}

std::vector<std::unique_ptr<ceres::CostFunction>> MakeCostFunctions(
    const Scene& scene, const std::vector<PhotometricTarget>& targets,
    PhotometricJacobians jacobians) {
  std::vector<std::unique_ptr<ceres::CostFunction>> costs;
  costs.reserve(scene.observations.size());
  for (const PhotometricObservation& obs : scene.observations) {
    costs.emplace_back(CreatePhotometricCostFunction(&scene.patches[obs.point],
                                                     &targets[obs.target],
                                                     obs.weight, jacobians));
  }
  return costs;
}

std::vector<const ceres::CostFunction*> BlockPointers(
    const std::vector<std::unique_ptr<ceres::CostFunction>>& costs) {
  std::vector<const ceres::CostFunction*> pointers;
  pointers.reserve(costs.size());
  for (const auto& cost : costs) pointers.push_back(cost.get());
  return pointers;
}

struct LmFigures {
  int iterations = 0;
  double seconds_per_iteration = 0.0;
  double jacobian_seconds_per_evaluation = 0.0;
  double residual_seconds_per_evaluation = 0.0;
  double linear_solver_seconds_per_solve = 0.0;
  double initial_cost = 0.0;  // eq. (1), 2 × Ceres' cost
  double final_cost = 0.0;
};

LmFigures RunLm(const Scene& scene,
                const std::vector<PhotometricTarget>& targets,
                int64_t num_observations, PhotometricJacobians jacobians) {
  std::vector<FrameParameters> frames = scene.frames;
  std::vector<double> inv_dist = scene.inv_dist;
  ceres::Problem problem;
  ceres::Manifold* manifold = CreateFrameManifold(jacobians);
  for (FrameParameters& frame : frames) {
    problem.AddParameterBlock(frame.data(), kFrameAmbientSize, manifold);
  }
  for (int64_t n = 0; n < num_observations; ++n) {
    const PhotometricObservation& obs = scene.observations[n];
    problem.AddResidualBlock(CreatePhotometricCostFunction(
                                 &scene.patches[obs.point],
                                 &targets[obs.target], obs.weight, jacobians),
                             nullptr, frames[obs.host].data(),
                             frames[obs.target].data(), &inv_dist[obs.point]);
    problem.SetParameterLowerBound(&inv_dist[obs.point], 0, 1e-6);
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::SPARSE_SCHUR;
  // As PhotometricProblem: no gradient evaluations in the bounds' line
  // search.
  solver_options.line_search_interpolation_type = ceres::QUADRATIC;
  solver_options.num_threads = 1;
  solver_options.max_num_iterations = 5;
  solver_options.function_tolerance = 0.0;
  solver_options.gradient_tolerance = 0.0;
  solver_options.parameter_tolerance = 0.0;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  LmFigures figures;
  figures.iterations = static_cast<int>(summary.iterations.size()) - 1;
  figures.seconds_per_iteration =
      summary.minimizer_time_in_seconds / std::max(figures.iterations, 1);
  figures.jacobian_seconds_per_evaluation =
      summary.jacobian_evaluation_time_in_seconds /
      std::max(summary.num_jacobian_evaluations, 1);
  figures.residual_seconds_per_evaluation =
      summary.residual_evaluation_time_in_seconds /
      std::max(summary.num_residual_evaluations, 1);
  figures.linear_solver_seconds_per_solve =
      summary.linear_solver_time_in_seconds /
      std::max(summary.num_linear_solves, 1);
  figures.initial_cost = 2.0 * summary.initial_cost;
  figures.final_cost = 2.0 * summary.final_cost;
  return figures;
}

void PrintLm(const char* name, const LmFigures& lm, int64_t num_observations,
             bool last) {
  const double per_obs_us = 1e6 / static_cast<double>(num_observations);
  std::printf(
      "    \"%s\": {\"iterations\": %d, \"us_per_observation_per_iteration\": "
      "%.4f, \"jacobian_eval_us_per_observation\": %.4f, "
      "\"residual_eval_us_per_observation\": %.4f, "
      "\"linear_solve_us_per_observation\": %.4f, \"initial_cost\": %.6g, "
      "\"final_cost\": %.6g}%s\n",
      name, lm.iterations, lm.seconds_per_iteration * per_obs_us,
      lm.jacobian_seconds_per_evaluation * per_obs_us,
      lm.residual_seconds_per_evaluation * per_obs_us,
      lm.linear_solver_seconds_per_solve * per_obs_us, lm.initial_cost,
      lm.final_cost, last ? "" : ",");
}

int Run(const BenchOptions& options) {
  const auto setup_start = std::chrono::steady_clock::now();
  const Scene scene = MakeScene(options);
  const std::vector<PhotometricTarget> targets = MakeTargets(scene);
  const auto analytic =
      MakeCostFunctions(scene, targets, PhotometricJacobians::kAnalytic);
  const auto autodiff =
      MakeCostFunctions(scene, targets, PhotometricJacobians::kAutodiff);
  const std::vector<const ceres::CostFunction*> analytic_blocks =
      BlockPointers(analytic);
  const std::vector<const ceres::CostFunction*> autodiff_blocks =
      BlockPointers(autodiff);
  const double setup_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() -
                                    setup_start)
          .count();
  const PhotometricCostSummary cost = EvaluatePhotometricCost(
      scene.camera,
      [&] {
        std::vector<const Image*> images;
        for (const Image& image : scene.images) images.push_back(&image);
        return images;
      }(),
      scene.frames, scene.patches, scene.inv_dist, scene.observations,
      PhotometricOptions());

  // Map order (point by point, host by host), and a random order in which
  // nearly every block misses the caches on its target image.
  std::vector<size_t> map_order(scene.observations.size());
  for (size_t n = 0; n < map_order.size(); ++n) map_order[n] = n;
  std::vector<size_t> shuffled = map_order;
  std::shuffle(shuffled.begin(), shuffled.end(), std::mt19937(options.seed));

  // Best of `repeats` passes; the variants alternate within each round so
  // that load from other processes affects them alike. Index: 4 * order +
  // 2 * with_jacobians + autodiff.
  double best[8];
  std::fill(best, best + 8, 1e30);
  double checksum = 0.0;
  for (int round = 0; round < options.repeats; ++round) {
    for (int variant = 0; variant < 8; ++variant) {
      const std::vector<size_t>& order = variant < 4 ? map_order : shuffled;
      const bool with_jacobians = (variant & 2) != 0;
      const auto& costs =
          (variant & 1) != 0 ? autodiff_blocks : analytic_blocks;
      best[variant] = std::min(
          best[variant],
          TimeEvaluatePass(costs, scene.observations, scene.frames,
                           scene.inv_dist, order, with_jacobians, &checksum));
    }
  }
  double ns[8];
  for (int variant = 0; variant < 8; ++variant) {
    ns[variant] = 1e9 * best[variant] / scene.observations.size();
  }

  const int64_t lm_observations =
      std::min<int64_t>(options.lm_observations, scene.observations.size());
  const LmFigures lm_analytic =
      RunLm(scene, targets, lm_observations, PhotometricJacobians::kAnalytic);
  const LmFigures lm_autodiff =
      RunLm(scene, targets, lm_observations, PhotometricJacobians::kAutodiff);

  const int64_t total_pixels =
      cost.num_valid + cost.num_out_of_image + cost.num_behind_camera;
  std::printf("{\n");
  std::printf("  \"camera\": \"radtan 752x480 (EuRoC cam0)\",\n");
  std::printf("  \"frames\": %d,\n  \"points\": %zu,\n", kNumFrames,
              scene.patches.size());
  std::printf("  \"observations\": %zu,\n", scene.observations.size());
  std::printf(
      "  \"valid_pixel_fraction\": %.4f,\n",
      static_cast<double>(cost.num_valid) / std::max<int64_t>(total_pixels, 1));
  std::printf("  \"setup_seconds\": %.2f,\n  \"repeats\": %d,\n", setup_seconds,
              options.repeats);
  std::printf(
      "  \"bytes_per_block\": {\"analytic\": %zu, "
      "\"autodiff\": %zu},\n",
      sizeof(PhotometricCostFunction),
      sizeof(ceres::AutoDiffCostFunction<PhotometricAutoDiffCost, 8, 9, 9, 1>) +
          sizeof(PhotometricAutoDiffCost));
  for (int order = 0; order < 2; ++order) {
    const double* v = ns + 4 * order;
    std::printf(
        "  \"%s\": {\"evaluate_ns_per_block\": {\"analytic_residuals\": "
        "%.1f, \"autodiff_residuals\": %.1f, \"analytic_jacobians\": %.1f, "
        "\"autodiff_jacobians\": %.1f}, \"ratio_autodiff_over_analytic\": "
        "{\"residuals\": %.2f, \"jacobians\": %.2f}},\n",
        order == 0 ? "map_order" : "shuffled_order", v[0], v[1], v[2], v[3],
        v[1] / v[0], v[3] / v[2]);
  }
  std::printf(
      "  \"lm\": {\n    \"observations\": %lld,\n"
      "    \"linear_solver\": \"SPARSE_SCHUR\",\n"
      "    \"threads\": 1,\n",
      static_cast<long long>(lm_observations));
  PrintLm("analytic", lm_analytic, lm_observations, false);
  PrintLm("autodiff", lm_autodiff, lm_observations, true);
  std::printf("  },\n");
  std::printf("  \"peak_rss_bytes\": %lld,\n  \"checksum\": %.6g\n}\n",
              static_cast<long long>(PeakRssBytes()), checksum);
  return 0;
}

int Main(int argc, char** argv) {
  BenchOptions options;
  CLI::App app(
      "Throughput of the photometric residual blocks, analytic vs autodiff "
      "Jacobians, and one Ceres LM run with each on a smaller problem; "
      "writes one JSON object to stdout.",
      "dpba_bench_residual");
  app.add_option("--observations", options.observations,
                 "residual blocks of the generated scene, >= 1")
      ->capture_default_str()
      ->check(AtLeast(1));
  app.add_option("--lm_observations", options.lm_observations,
                 "residual blocks of the LM problem, >= 1")
      ->capture_default_str()
      ->check(AtLeast(1));
  app.add_option("--repeats", options.repeats,
                 "timed passes per variant (the best counts), >= 1")
      ->capture_default_str()
      ->check(AtLeast(1));
  app.add_option("--seed", options.seed, "seed of the scene, >= 1")
      ->capture_default_str()
      ->check(AtLeast(1));
  if (const auto exit_code = ParseCommandLine(&app, argc, argv)) {
    return *exit_code;
  }
  return RunProgram("dpba_bench_residual", [&] { return Run(options); });
}

}  // namespace
}  // namespace dpba

int main(int argc, char** argv) { return dpba::Main(argc, argv); }
