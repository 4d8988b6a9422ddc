#include "common/stages/pgo.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "common/util/options.h"

namespace dpba {
namespace {

// Parameter block of one frame's world_from_cam Sim(3) S_i:
// [qx qy qz qw | tx ty tz | log s] (Eigen quaternion order), 7-dof tangent.
constexpr int kSim3BlockSize = 8;
using Sim3Block = std::array<double, kSim3BlockSize>;
using Sim3Manifold = ceres::ProductManifold<ceres::EigenQuaternionManifold,
                                            ceres::EuclideanManifold<4>>;

// PGO is small and cheap: solve it tightly.
constexpr double kFunctionTolerance = 1e-12;
constexpr double kParameterTolerance = 1e-12;
constexpr double kGradientTolerance = 1e-14;

using Vec7 = Eigen::Matrix<double, 7, 1>;

// Residual of one edge with measurement Z = a_from_b (the pose of b in the
// frame of a): r = W (Log_SO3(R_e), t_e, log s_e) of the error
// E = Z^-1 S_a^-1 S_b, which is the identity when the edge is satisfied.
class Sim3EdgeCost {
 public:
  Sim3EdgeCost(const Sim3& a_from_b_measured, const Vec7& sqrt_information)
      : b_from_a_measured_(a_from_b_measured.Inverse()),
        log_scale_measured_(std::log(a_from_b_measured.scale)),
        sqrt_information_(sqrt_information) {}

  static ceres::CostFunction* Create(const Sim3& a_from_b_measured,
                                     const Vec7& sqrt_information) {
    return new ceres::AutoDiffCostFunction<Sim3EdgeCost, 7, kSim3BlockSize,
                                           kSim3BlockSize>(
        new Sim3EdgeCost(a_from_b_measured, sqrt_information));
  }

  template <typename T>
  bool operator()(const T* world_from_a, const T* world_from_b,
                  T* residual) const {
    using Vec3T = Eigen::Matrix<T, 3, 1>;
    using QuatT = Eigen::Quaternion<T>;
    using std::exp;
    const Eigen::Map<const QuatT> q_world_a(world_from_a);
    const Eigen::Map<const Vec3T> t_world_a(world_from_a + 4);
    const Eigen::Map<const QuatT> q_world_b(world_from_b);
    const Eigen::Map<const Vec3T> t_world_b(world_from_b + 4);

    // Estimated a_from_b = S_a^-1 S_b.
    const QuatT q_a_world = q_world_a.conjugate();
    const QuatT q_a_b = q_a_world * q_world_b;
    const Vec3T t_a_b =
        exp(-world_from_a[7]) * (q_a_world * (t_world_b - t_world_a));
    const T log_s_a_b = world_from_b[7] - world_from_a[7];

    // E = Z^-1 (a_from_b); Z^-1 = b_from_a_measured_.
    const QuatT q_meas = b_from_a_measured_.rotation.cast<T>();
    const QuatT q_e = q_meas * q_a_b;
    const T q_e_wxyz[4] = {q_e.w(), q_e.x(), q_e.y(), q_e.z()};
    ceres::QuaternionToAngleAxis(q_e_wxyz, residual);
    const Vec3T t_e = T(b_from_a_measured_.scale) * (q_meas * t_a_b) +
                      b_from_a_measured_.translation.cast<T>();
    residual[3] = t_e.x();
    residual[4] = t_e.y();
    residual[5] = t_e.z();
    residual[6] = log_s_a_b - T(log_scale_measured_);

    for (int k = 0; k < 7; ++k) residual[k] *= T(sqrt_information_[k]);
    return true;
  }

 private:
  Sim3 b_from_a_measured_;
  double log_scale_measured_;
  Vec7 sqrt_information_;
};

Vec7 SqrtInformation(double rotation, double translation, double scale) {
  Vec7 w;
  w << rotation, rotation, rotation, translation, translation, translation,
      scale;
  return w;
}

struct MeasuredLoop {
  int64_t index_a;
  int64_t index_b;
  Sim3 a_from_b;
};

// The measured loop edges as frame indices; throws on invalid edges.
std::vector<MeasuredLoop> CollectMeasuredLoops(const Map& map) {
  std::vector<MeasuredLoop> loops;
  for (const LoopEdge& edge : map.loops) {
    if (!edge.a_from_b) continue;
    const int64_t index_a = map.FrameIndex(edge.a);
    const int64_t index_b = map.FrameIndex(edge.b);
    const std::string name =
        "loop edge " + std::to_string(edge.a) + "-" + std::to_string(edge.b);
    if (index_a < 0 || index_b < 0) {
      throw std::invalid_argument("RunPoseGraphOptimization: " + name +
                                  " names an unknown frame");
    }
    if (index_a == index_b) {
      throw std::invalid_argument("RunPoseGraphOptimization: " + name +
                                  " connects a frame to itself");
    }
    const double scale = edge.a_from_b->scale;
    if (!(std::isfinite(scale) && scale > 0.0)) {
      throw std::invalid_argument("RunPoseGraphOptimization: " + name +
                                  " has scale " + std::to_string(scale) +
                                  ", which is not positive");
    }
    loops.push_back({index_a, index_b, *edge.a_from_b});
  }
  return loops;
}

// Index in map.frames of each point's host; throws on an unknown host.
std::vector<int64_t> HostIndices(const Map& map) {
  std::vector<int64_t> hosts(map.points.size());
  for (size_t p = 0; p < map.points.size(); ++p) {
    hosts[p] = map.FrameIndex(map.points[p].host);
    if (hosts[p] < 0) {
      throw std::invalid_argument("RunPoseGraphOptimization: point " +
                                  std::to_string(map.points[p].id) +
                                  " has unknown host frame " +
                                  std::to_string(map.points[p].host));
    }
  }
  return hosts;
}

Sim3Block ToBlock(const Sim3& world_from_cam) {
  const Quat& q = world_from_cam.rotation;
  const Vec3& t = world_from_cam.translation;
  return {q.x(), q.y(), q.z(), q.w(),
          t.x(), t.y(), t.z(), std::log(world_from_cam.scale)};
}

Sim3 FromBlock(const Sim3Block& block) {
  return Sim3(Quat(block[3], block[0], block[1], block[2]),
              Vec3(block[4], block[5], block[6]), std::exp(block[7]));
}

bool Positive(double value, const char* name, std::string* why) {
  return CheckField(std::isfinite(value) && value > 0.0, name, "positive",
                    value, why);
}

}  // namespace

bool PgoOptions::Check(std::string* why) const {
  return CheckField(max_iterations > 0, "max_iterations", "positive",
                    max_iterations, why) &&
         CheckField(num_threads > 0, "num_threads", "positive", num_threads,
                    why) &&
         Positive(odometry_rotation_weight, "odometry_rotation_weight", why) &&
         Positive(odometry_translation_weight, "odometry_translation_weight",
                  why) &&
         Positive(odometry_scale_weight, "odometry_scale_weight", why) &&
         Positive(loop_rotation_weight, "loop_rotation_weight", why) &&
         Positive(loop_translation_weight, "loop_translation_weight", why) &&
         Positive(loop_scale_weight, "loop_scale_weight", why);
}

PgoResult RunPoseGraphOptimization(const PgoOptions& options, Map* map) {
  std::string why;
  if (!options.Check(&why)) {
    throw std::invalid_argument("PgoOptions: " + why);
  }
  PgoResult result;
  if (!options.enabled) {
    result.skipped_reason = "disabled (pgo.enabled is false)";
    return result;
  }
  map->RebuildIndex();
  const std::vector<MeasuredLoop> loops = CollectMeasuredLoops(*map);
  const std::vector<int64_t> hosts = HostIndices(*map);
  if (loops.empty()) {
    result.skipped_reason = "no loop edge with a measurement";
    return result;
  }

  // Frames in timestamp order (ties by position): odometry edges join
  // neighbours, and the first one fixes the gauge.
  const size_t num_frames = map->frames.size();
  std::vector<size_t> order(num_frames);
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t x, size_t y) {
    return map->frames[x].timestamp < map->frames[y].timestamp;
  });

  // S_i starts at the SE(3) world_from_cam with scale 1.
  std::vector<Sim3> initial_world_from_cam(num_frames);
  std::vector<Sim3Block> blocks(num_frames);
  for (size_t i = 0; i < num_frames; ++i) {
    const SE3 world_from_cam = map->frames[i].cam_from_world.Inverse();
    initial_world_from_cam[i] =
        Sim3(world_from_cam.rotation, world_from_cam.translation, 1.0);
    blocks[i] = ToBlock(initial_world_from_cam[i]);
  }

  Sim3Manifold manifold;
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  for (Sim3Block& block : blocks) {
    problem.AddParameterBlock(block.data(), kSim3BlockSize, &manifold);
  }
  problem.SetParameterBlockConstant(blocks[order.front()].data());

  const Vec7 odometry_weight = SqrtInformation(
      options.odometry_rotation_weight, options.odometry_translation_weight,
      options.odometry_scale_weight);
  for (size_t k = 0; k + 1 < num_frames; ++k) {
    const size_t index_a = order[k];
    const size_t index_b = order[k + 1];
    const Sim3 a_from_b = initial_world_from_cam[index_a].Inverse() *
                          initial_world_from_cam[index_b];
    problem.AddResidualBlock(Sim3EdgeCost::Create(a_from_b, odometry_weight),
                             nullptr, blocks[index_a].data(),
                             blocks[index_b].data());
    ++result.num_odometry_edges;
  }
  const Vec7 loop_weight = SqrtInformation(options.loop_rotation_weight,
                                           options.loop_translation_weight,
                                           options.loop_scale_weight);
  for (const MeasuredLoop& loop : loops) {
    problem.AddResidualBlock(Sim3EdgeCost::Create(loop.a_from_b, loop_weight),
                             nullptr, blocks[loop.index_a].data(),
                             blocks[loop.index_b].data());
    ++result.num_loop_edges;
  }

  ceres::Solver::Options solver_options;
  solver_options.minimizer_type = ceres::TRUST_REGION;
  solver_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.num_threads = options.num_threads;
  solver_options.function_tolerance = kFunctionTolerance;
  solver_options.parameter_tolerance = kParameterTolerance;
  solver_options.gradient_tolerance = kGradientTolerance;
  solver_options.logging_type = ceres::SILENT;

  const auto start = std::chrono::steady_clock::now();
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  result.time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  result.iterations =
      summary.num_successful_steps + summary.num_unsuccessful_steps;
  result.termination = ceres::TerminationTypeToString(summary.termination_type);
  result.solver_message = summary.message;
  if (!summary.IsSolutionUsable()) {
    result.failed = true;
    return result;
  }
  // Σ ||r||², twice Ceres' cost; the final one at the state kept.
  result.initial_sum_of_squares = 2.0 * summary.initial_cost;
  double final_cost = 0.0;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), &final_cost, nullptr,
                   nullptr, nullptr);
  result.final_sum_of_squares = 2.0 * final_cost;

  // Sec. 3.1: keep (R_i', t_i') as the pose and fold the scale s_i' into
  // the hosted points, X_world = R_i' (s_i' bearing / d) + t_i', so
  // d <- d / s_i'.
  result.scale_per_frame.resize(num_frames);
  for (size_t i = 0; i < num_frames; ++i) {
    const Sim3 world_from_cam = FromBlock(blocks[i]);
    map->frames[i].cam_from_world =
        SE3(world_from_cam.rotation, world_from_cam.translation).Inverse();
    result.scale_per_frame[i] = world_from_cam.scale;
  }
  for (size_t p = 0; p < map->points.size(); ++p) {
    map->points[p].inv_dist_host /= result.scale_per_frame[hosts[p]];
  }
  result.ran = true;
  return result;
}

}  // namespace dpba
