#include "common/photometric/native_solver.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <ceres/cost_function.h>
#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "common/photometric/frame_manifold.h"
#include "common/photometric/map_problem.h"
#include "common/photometric/photometric_problem.h"
#include "common/photometric/photometric_residual.h"
#include "tests/support/check_message.h"
#include "tests/support/photometric_test_scene.h"
#include "tests/support/tiny_scene.h"

namespace dpba {
namespace {

using photometric_test::Scientific;
using test_support::TinyScene;

// The native and the dense reference assemble the same products in a
// different order; the solves differ by the system's conditioning.
constexpr double kSystemRelTol = 1e-8;
constexpr double kStepRelTol = 1e-8;
// Costs of the same terms summed in a different order.
constexpr double kCostRelTol = 1e-12;
// Native and Ceres LM from the same start (issue 12).
constexpr double kFirstIterationRelTol = 1e-6;
constexpr double kFreeGaugeFirstIterationRelTol = 1e-5;
constexpr double kFinalCostRelTol = 1e-3;
// Both run to convergence (issue 22).
constexpr double kConvergedCostRelTol = 5e-4;
constexpr double kRadiusRelTol = 1e-6;
constexpr double kPathStepRelTol = 1e-5;
constexpr size_t kComparedIterations = 6;
// The lambdas of the last steps: near convergence the step quality is the
// ratio of cost changes a few digits above round-off.
constexpr double kLambdaRelTol = 1e-3;
constexpr double kMinInvDist = 1e-6;

const TinyScene& Tiny() {
  static const TinyScene* scene = new TinyScene(test_support::MakeTinyScene(3));
  return *scene;
}

std::vector<const Image*> ImagePointers(const TinyScene& scene) {
  std::vector<const Image*> images;
  for (const Image& image : scene.images) images.push_back(&image);
  return images;
}

// The tiny map at its odometry init; with `penalised`, frame 0 constant and
// penalties on every third frame towards targets moved in the tangent.
PhotometricProblemData MakeData(bool penalised) {
  PhotometricProblemData data =
      MakeCentralProblemData(Tiny().synthetic.map, Tiny().images);
  if (!penalised) return data;
  data.constant_frames.push_back(0);
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  const FrameManifold manifold;
  for (int64_t i = 0; i < static_cast<int64_t>(data.frames.size()); i += 3) {
    FramePenalty penalty;
    penalty.frame = i;
    double delta[kFrameTangentSize];
    for (int k = 0; k < kFrameTangentSize; ++k) {
      delta[k] = (k < 3 ? 1e-3 : k < 6 ? 5e-3 : 0.1) * normal(rng);
    }
    manifold.Plus(data.frames[i].data(), delta, penalty.global.data());
    penalty.rho = {1e4, 2e4, 3e3, 10.0};
    data.penalties.push_back(penalty);
  }
  return data;
}

// A native solver over its own data and targets, prepared as
// PhotometricProblem prepares them.
struct NativeFixture {
  explicit NativeFixture(PhotometricProblemData problem_data,
                         const NativeLmOptions& lm_options = {})
      : data(std::move(problem_data)) {
    PreparePhotometricProblemData(&data, ImagePointers(Tiny()), kMinInvDist);
    for (const Image* image : ImagePointers(Tiny())) {
      targets.emplace_back(&data.camera, image, PhotometricOptions());
    }
    solver = std::make_unique<NativeSolver>(&data, &targets, kMinInvDist,
                                            lm_options);
  }
  NativeFixture(const NativeFixture&) = delete;
  NativeFixture& operator=(const NativeFixture&) = delete;

  PhotometricProblemData data;
  std::vector<PhotometricTarget> targets;
  std::unique_ptr<NativeSolver> solver;
};

// JᵀJ and Jᵀf of all variable terms, dense, straight from the blocks'
// Jacobians: columns 8 b.. for frame block b, then one per problem point.
struct DenseNormalEquations {
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  int64_t num_frame_columns = 0;
};

DenseNormalEquations BuildDense(const NativeFixture& native) {
  const NativeSolver& solver = *native.solver;
  const PhotometricProblemData& data = native.data;
  const int64_t num_frame_columns =
      kFrameTangentSize * solver.num_frame_blocks();
  std::vector<int64_t> point_column(data.inv_dist.size(), -1);
  for (size_t p = 0; p < solver.problem_points().size(); ++p) {
    point_column[solver.problem_points()[p]] =
        num_frame_columns + static_cast<int64_t>(p);
  }
  const int64_t n =
      num_frame_columns + static_cast<int64_t>(solver.problem_points().size());
  DenseNormalEquations dense;
  dense.num_frame_columns = num_frame_columns;
  dense.H = Eigen::MatrixXd::Zero(n, n);
  dense.g = Eigen::VectorXd::Zero(n);
  // Adds one block's rows: J (rows x columns.size()), columns < 0 dropped.
  auto add = [&](const Eigen::MatrixXd& J, const Eigen::VectorXd& f,
                 const std::vector<int64_t>& columns) {
    for (size_t a = 0; a < columns.size(); ++a) {
      if (columns[a] < 0) continue;
      dense.g[columns[a]] += J.col(a).dot(f);
      for (size_t b = 0; b < columns.size(); ++b) {
        if (columns[b] >= 0) {
          dense.H(columns[a], columns[b]) += J.col(a).dot(J.col(b));
        }
      }
    }
  };
  auto frame_columns = [&](int64_t frame, std::vector<int64_t>* columns) {
    const int64_t block = solver.frame_block(frame);
    for (int k = 0; k < kFrameTangentSize; ++k) {
      columns->push_back(block < 0 ? -1 : kFrameTangentSize * block + k);
    }
  };
  const std::vector<PhotometricTarget>& targets = native.targets;
  for (const PhotometricObservation& obs : data.observations) {
    const std::unique_ptr<ceres::CostFunction> cost(
        CreatePhotometricCostFunction(&data.patches[obs.point],
                                      &targets[obs.target], obs.weight,
                                      PhotometricJacobians::kAnalytic));
    Eigen::Matrix<double, kPatternSize, kFrameAmbientSize, Eigen::RowMajor>
        J_host, J_target;
    Eigen::Matrix<double, kPatternSize, 1> J_inv_dist, f;
    const double* parameters[3] = {data.frames[obs.host].data(),
                                   data.frames[obs.target].data(),
                                   &data.inv_dist[obs.point]};
    double* jacobians[3] = {J_host.data(), J_target.data(), J_inv_dist.data()};
    cost->Evaluate(parameters, f.data(), jacobians);
    Eigen::MatrixXd J(kPatternSize, 2 * kFrameTangentSize + 1);
    J << J_host.leftCols<kFrameTangentSize>(),
        J_target.leftCols<kFrameTangentSize>(), J_inv_dist;
    std::vector<int64_t> columns;
    frame_columns(obs.host, &columns);
    frame_columns(obs.target, &columns);
    columns.push_back(point_column[obs.point]);
    add(J, f, columns);
  }
  for (const FramePenalty& penalty : data.penalties) {
    if (solver.frame_block(penalty.frame) < 0) continue;
    const std::unique_ptr<ceres::CostFunction> cost(
        CreateFramePenaltyCostFunction(&penalty,
                                       PhotometricJacobians::kAnalytic));
    Eigen::Matrix<double, kPenaltyResiduals, kFrameAmbientSize, Eigen::RowMajor>
        J_frame;
    Eigen::Matrix<double, kPenaltyResiduals, 1> f;
    const double* parameters[1] = {data.frames[penalty.frame].data()};
    double* jacobians[1] = {J_frame.data()};
    cost->Evaluate(parameters, f.data(), jacobians);
    std::vector<int64_t> columns;
    frame_columns(penalty.frame, &columns);
    add(J_frame.leftCols<kFrameTangentSize>(), f, columns);
  }
  return dense;
}

// H + λ D with Ceres' D = diag(H) clamped to [1e-6, 1e32].
Eigen::MatrixXd Damped(const Eigen::MatrixXd& H, double lambda) {
  Eigen::MatrixXd damped = H;
  const NativeLmOptions lm;
  for (Eigen::Index k = 0; k < H.rows(); ++k) {
    damped(k, k) +=
        lambda * std::clamp(H(k, k), lm.min_lm_diagonal, lm.max_lm_diagonal);
  }
  return damped;
}

double RelativeError(const Eigen::MatrixXd& actual,
                     const Eigen::MatrixXd& expected) {
  return (actual - expected).norm() / expected.norm();
}

class NativeSolverSystem : public ::testing::TestWithParam<bool> {};

// Central or penalised, and the initial radius 1/λ (1e12: nearly
// Gauss-Newton).
class NativeSolverVsCeres
    : public ::testing::TestWithParam<std::tuple<bool, double>> {};

TEST_P(NativeSolverSystem, ReducedSystemIsSchurComplementOfDense) {
  const NativeFixture native(MakeData(GetParam()));
  NativeSolver& solver = *native.solver;
  EXPECT_EQ(
      solver.num_frame_blocks(),
      static_cast<int64_t>(native.data.frames.size()) - (GetParam() ? 1 : 0));
  solver.Linearize();
  const double lambda = 1e-4;
  solver.Reduce(lambda);
  const DenseNormalEquations dense = BuildDense(native);
  const int64_t nf = dense.num_frame_columns;
  const int64_t np = dense.H.rows() - nf;
  ASSERT_GT(np, 100);
  const Eigen::MatrixXd N = Damped(dense.H, lambda);
  // The points' block of N is diagonal: each point is one unknown.
  const Eigen::VectorXd inv_C =
      N.bottomRightCorner(np, np).diagonal().cwiseInverse();
  const Eigen::MatrixXd B = N.topRightCorner(nf, np);
  const Eigen::MatrixXd S =
      N.topLeftCorner(nf, nf) - B * inv_C.asDiagonal() * B.transpose();
  const Eigen::VectorXd b =
      -dense.g.head(nf) + B * inv_C.asDiagonal() * dense.g.tail(np);

  const Eigen::MatrixXd S_native =
      Eigen::MatrixXd(solver.reduced_matrix()).selfadjointView<Eigen::Lower>();
  const double matrix_error = RelativeError(S_native, S);
  const double rhs_error = RelativeError(solver.reduced_rhs(), b);
  RecordProperty("matrix_rel_error", Scientific(matrix_error));
  RecordProperty("rhs_rel_error", Scientific(rhs_error));
  EXPECT_LT(matrix_error, kSystemRelTol);
  EXPECT_LT(rhs_error, kSystemRelTol);
}

TEST_P(NativeSolverSystem, StepEqualsDenseDampedSolve) {
  const NativeFixture native(MakeData(GetParam()));
  NativeSolver& solver = *native.solver;
  solver.Linearize();
  const double lambda = 1e-4;
  Eigen::VectorXd frame_step, point_step;
  ASSERT_TRUE(solver.ComputeStep(lambda, &frame_step, &point_step));
  const DenseNormalEquations dense = BuildDense(native);
  const Eigen::VectorXd step = Damped(dense.H, lambda).ldlt().solve(-dense.g);
  const int64_t nf = dense.num_frame_columns;
  const double frame_error = RelativeError(frame_step, step.head(nf));
  const double point_error =
      RelativeError(point_step, step.tail(step.size() - nf));
  RecordProperty("frame_step_rel_error", Scientific(frame_error));
  RecordProperty("point_step_rel_error", Scientific(point_error));
  EXPECT_LT(frame_error, kStepRelTol);
  EXPECT_LT(point_error, kStepRelTol);
}

// Native and Ceres LM (line search off unless asked) from the same start:
// the same
// accepted and rejected steps, first-iteration and final costs; with
// `well_conditioned`, the same radii, step norms and lambdas too (with a free
// gauge barely damped, steps along it are determined by round-off only, and
// the costs still agree).
void ExpectSameSolve(PhotometricProblemData data, double min_inv_dist,
                     const PhotometricSolveOptions& options,
                     bool well_conditioned) {
  PhotometricProblem ceres_problem(data, ImagePointers(Tiny()),
                                   PhotometricOptions(), min_inv_dist,
                                   PhotometricSolver::kCeres);
  PhotometricProblem native(std::move(data), ImagePointers(Tiny()),
                            PhotometricOptions(), min_inv_dist,
                            PhotometricSolver::kNative);
  const PhotometricSolveSummary expected = ceres_problem.Solve(options);
  const PhotometricSolveSummary actual = native.Solve(options);
  ASSERT_TRUE(expected.IsSolutionUsable()) << expected.message;
  ASSERT_TRUE(actual.IsSolutionUsable()) << actual.message;
  ASSERT_GE(expected.iterations.size(), 2u);
  ASSERT_GE(actual.iterations.size(), 2u);
  std::string costs;
  for (size_t k = 0;
       k < std::max(expected.iterations.size(), actual.iterations.size());
       ++k) {
    auto cost = [k](const PhotometricSolveSummary& summary) {
      return k < summary.iterations.size()
                 ? Scientific(summary.iterations[k].candidate_cost)
                 : std::string("-");
    };
    costs += cost(expected) + "/" + cost(actual) + " ";
  }
  ::testing::Test::RecordProperty("ceres_native_candidate_costs", costs);
  EXPECT_EQ(actual.termination_type, expected.termination_type);
  EXPECT_NEAR(actual.initial_photometric_cost,
              expected.initial_photometric_cost,
              kCostRelTol * expected.initial_photometric_cost);
  EXPECT_NEAR(actual.iterations[0].cost, expected.iterations[0].cost,
              kCostRelTol * expected.iterations[0].cost);
  const double first = expected.iterations[1].candidate_cost;
  const double first_error =
      std::abs(actual.iterations[1].candidate_cost - first) / first;
  ::testing::Test::RecordProperty("first_iteration_cost_rel_error",
                                  Scientific(first_error));
  // With the free gauge barely damped (λ = 1e-12, no constant frame) the
  // first step along the gauge is round-off: 1e-6 apart, where every other
  // case agrees to 1e-14.
  EXPECT_LT(first_error, well_conditioned ? kFirstIterationRelTol
                                          : kFreeGaugeFirstIterationRelTol);
  const double final_cost = expected.iterations.back().cost;
  const double final_error =
      std::abs(actual.iterations.back().cost - final_cost) / final_cost;
  ::testing::Test::RecordProperty("final_cost_rel_error",
                                  Scientific(final_error));
  EXPECT_LT(final_error, kFinalCostRelTol);
  EXPECT_NEAR(actual.final_photometric_cost + actual.final_penalty_cost,
              actual.iterations.back().cost,
              kCostRelTol * actual.iterations.back().cost);
  auto accepted = [](const PhotometricSolveSummary& summary) {
    std::string flags;
    for (size_t k = 1; k < summary.iterations.size(); ++k) {
      flags += summary.iterations[k].successful ? "+" : "-";
    }
    return flags;
  };
  ::testing::Test::RecordProperty("ceres_steps_accepted", accepted(expected));
  EXPECT_EQ(accepted(actual), accepted(expected));
  EXPECT_EQ(actual.num_successful_iterations,
            expected.num_successful_iterations);
  for (size_t k = 1;
       k < std::min<size_t>(kComparedIterations, expected.iterations.size());
       ++k) {
    ASSERT_LT(k, actual.iterations.size());
    const PhotometricIterationRecord& e = expected.iterations[k];
    const PhotometricIterationRecord& a = actual.iterations[k];
    EXPECT_EQ(a.successful, e.successful) << "iteration " << k;
    if (!well_conditioned) continue;
    EXPECT_NEAR(a.trust_region_radius, e.trust_region_radius,
                kRadiusRelTol * e.trust_region_radius)
        << "iteration " << k;
    // The first step is from the same state; later ones from states that
    // differ by the round-off of earlier steps, amplified by nearly
    // Gauss-Newton steps (radius 1e12: 4e-7 apart by iteration 4).
    const double tolerance = k == 1 ? kStepRelTol : kPathStepRelTol;
    EXPECT_NEAR(a.step_norm, e.step_norm, tolerance * e.step_norm)
        << "iteration " << k;
  }
  if (!well_conditioned) return;
  EXPECT_NEAR(actual.last_successful_lambda, expected.last_successful_lambda,
              kLambdaRelTol * expected.last_successful_lambda);
  EXPECT_NEAR(actual.min_successful_lambda, expected.min_successful_lambda,
              kLambdaRelTol * expected.min_successful_lambda);
}

TEST_P(NativeSolverVsCeres, SolveMatchesCeresPath) {
  const bool penalised = std::get<0>(GetParam());
  PhotometricSolveOptions options;
  options.line_search = false;
  options.initial_trust_region_radius = std::get<1>(GetParam());
  ExpectSameSolve(MakeData(penalised), kMinInvDist, options,
                  penalised || options.initial_trust_region_radius <= 1e4);
}

// The central pba's solve: Ceres' projected Armijo search along each step,
// on both.
TEST_P(NativeSolverVsCeres, SolveWithLineSearchMatchesCeresPath) {
  const bool penalised = std::get<0>(GetParam());
  PhotometricSolveOptions options;
  options.line_search = true;
  options.initial_trust_region_radius = std::get<1>(GetParam());
  ExpectSameSolve(MakeData(penalised), kMinInvDist, options,
                  penalised || options.initial_trust_region_radius <= 1e4);
}

// The central pba's solve run to convergence with pba's limits (100
// iterations, Ceres' default tolerances): the native solver ends at Ceres'
// minimum. (From a start several pixels off the two can settle in
// different local minima: their paths part at round-off, and Ceres itself
// ends 0.4 % apart with another sparse library, docs/design.md "Solver".)
TEST(NativeSolver, ConvergesToTheCeresMinimum) {
  PhotometricSolveOptions options;
  options.max_iterations = 100;
  const PhotometricProblemData data = MakeData(false);
  PhotometricProblem ceres_problem(data, ImagePointers(Tiny()),
                                   PhotometricOptions(), kMinInvDist,
                                   PhotometricSolver::kCeres);
  PhotometricProblem native(data, ImagePointers(Tiny()), PhotometricOptions(),
                            kMinInvDist, PhotometricSolver::kNative);
  const PhotometricSolveSummary expected = ceres_problem.Solve(options);
  const PhotometricSolveSummary actual = native.Solve(options);
  ASSERT_EQ(expected.termination_type, ceres::CONVERGENCE) << expected.message;
  ASSERT_EQ(actual.termination_type, ceres::CONVERGENCE) << actual.message;
  const double error = std::abs(actual.final_photometric_cost -
                                expected.final_photometric_cost) /
                       expected.final_photometric_cost;
  ::testing::Test::RecordProperty("final_cost_rel_error", Scientific(error));
  EXPECT_LT(error, kConvergedCostRelTol);
}

// The local update's solve (suppl. B): stop after 2 successful steps.
TEST(NativeSolver, StopsAfterMaxSuccessfulIterationsAsCeres) {
  PhotometricSolveOptions options;
  options.line_search = false;
  options.max_successful_iterations = 2;
  ExpectSameSolve(MakeData(true), kMinInvDist, options, true);
}

// Every frame constant (a refit of the points alone, LocalUpdate::Refit):
// the reduced camera system is empty, and the solve still matches Ceres'.
// Under deploy/sanitize_tests.sh this once read past Eigen's empty outer
// index when the structure was built.
TEST(NativeSolver, PointsOnlyWhenEveryFrameIsConstant) {
  PhotometricProblemData data = MakeData(false);
  for (int64_t i = 0; i < static_cast<int64_t>(data.frames.size()); ++i) {
    data.constant_frames.push_back(i);
  }
  PhotometricSolveOptions options;
  options.line_search = false;
  options.max_iterations = 5;
  ExpectSameSolve(std::move(data), kMinInvDist, options, true);
}

// A lower bound above many inverse distances: raised at the start, and
// steps below it clipped, as Ceres clips them.
TEST(NativeSolver, ClipsInverseDistancesAsCeres) {
  PhotometricProblemData data = MakeData(true);
  std::vector<double> sorted = data.inv_dist;
  std::sort(sorted.begin(), sorted.end());
  const double min_inv_dist = sorted[sorted.size() / 3];
  PhotometricSolveOptions options;
  options.line_search = false;
  ExpectSameSolve(std::move(data), min_inv_dist, options, true);
}

// Every sum is taken in an order the problem fixes (native_solver.h), so
// the thread count changes nothing, not even round-off: the states after a
// whole solve are equal bit for bit (the issue asks for 1e-9).
TEST(NativeSolver, ThreadCountsGiveTheSamePoses) {
  PhotometricSolveOptions options;
  options.max_iterations = 15;
  std::vector<FrameParameters> frames_one_thread;
  std::vector<double> inv_dist_one_thread;
  std::vector<double> costs_one_thread;
  for (int num_threads : {1, 2, 3, 4}) {
    PhotometricProblem problem(MakeData(true), ImagePointers(Tiny()),
                               PhotometricOptions(), kMinInvDist,
                               PhotometricSolver::kNative);
    options.linear_system.num_threads = num_threads;
    const PhotometricSolveSummary summary = problem.Solve(options);
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
    std::vector<double> costs;
    for (const PhotometricIterationRecord& record : summary.iterations) {
      costs.push_back(record.candidate_cost);
    }
    if (num_threads == 1) {
      ASSERT_GE(summary.num_successful_iterations, 5);
      frames_one_thread = problem.frames();
      inv_dist_one_thread = problem.inv_dist();
      costs_one_thread = costs;
      continue;
    }
    double max_difference = 0.0;
    for (size_t i = 0; i < frames_one_thread.size(); ++i) {
      for (int k = 0; k < kFrameAmbientSize; ++k) {
        max_difference = std::max(
            max_difference,
            std::abs(problem.frames()[i][k] - frames_one_thread[i][k]));
      }
    }
    RecordProperty("max_pose_difference_" + std::to_string(num_threads),
                   Scientific(max_difference));
    EXPECT_EQ(max_difference, 0.0) << num_threads << " threads";
    EXPECT_EQ(problem.inv_dist(), inv_dist_one_thread)
        << num_threads << " threads";
    EXPECT_EQ(costs, costs_one_thread) << num_threads << " threads";
  }
}

// The local update's pattern: the structure is built once, each Solve
// starts from the state the last one left, with its own initial radius.
TEST(NativeSolver, RepeatedSolvesMatchCeres) {
  PhotometricProblemData data = MakeData(true);
  PhotometricProblem ceres_problem(data, ImagePointers(Tiny()),
                                   PhotometricOptions(), kMinInvDist,
                                   PhotometricSolver::kCeres);
  PhotometricProblem native(std::move(data), ImagePointers(Tiny()),
                            PhotometricOptions(), kMinInvDist,
                            PhotometricSolver::kNative);
  PhotometricSolveOptions options;
  options.line_search = false;
  options.max_iterations = 10;
  options.max_successful_iterations = 2;
  for (int solve = 0; solve < 3; ++solve) {
    const PhotometricSolveSummary expected = ceres_problem.Solve(options);
    const PhotometricSolveSummary actual = native.Solve(options);
    ASSERT_EQ(actual.iterations.size(), expected.iterations.size());
    for (size_t k = 0; k < expected.iterations.size(); ++k) {
      EXPECT_NEAR(actual.iterations[k].candidate_cost,
                  expected.iterations[k].candidate_cost,
                  kFirstIterationRelTol * expected.iterations[k].candidate_cost)
          << "solve " << solve << " iteration " << k;
    }
    options.initial_trust_region_radius =
        1.0 / std::min(1e-4, actual.min_successful_lambda);
  }
}

// Both factorisations of the reduced camera system give the same steps up
// to round-off; the second library is analysed in the solve that first
// uses it.
TEST(NativeSolver, SparseLibrariesTakeTheSameSteps) {
  PhotometricSolveOptions options;
  options.max_iterations = 5;
  std::vector<PhotometricSolveSummary> summaries;
  std::vector<std::vector<FrameParameters>> frames;
  for (SparseLibrary library :
       {SparseLibrary::kEigen, SparseLibrary::kSuiteSparse}) {
    PhotometricProblem problem(MakeData(true), ImagePointers(Tiny()),
                               PhotometricOptions(), kMinInvDist,
                               PhotometricSolver::kNative);
    options.linear_system.sparse_library = library;
    summaries.push_back(problem.Solve(options));
    ASSERT_TRUE(summaries.back().IsSolutionUsable());
    frames.push_back(problem.frames());
  }
  EXPECT_EQ(summaries[0].preprocessor_seconds, 0.0);
  EXPECT_GT(summaries[1].preprocessor_seconds, 0.0);
  ASSERT_EQ(summaries[0].iterations.size(), summaries[1].iterations.size());
  for (size_t k = 0; k < summaries[0].iterations.size(); ++k) {
    EXPECT_NEAR(summaries[1].iterations[k].candidate_cost,
                summaries[0].iterations[k].candidate_cost,
                kCostRelTol * 1e3 * summaries[0].iterations[k].candidate_cost)
        << "iteration " << k;
  }
  for (size_t i = 0; i < frames[0].size(); ++i) {
    for (int k = 0; k < kFrameAmbientSize; ++k) {
      EXPECT_NEAR(frames[1][i][k], frames[0][i][k], 1e-9);
    }
  }
}

// A step that cannot be taken (here the damping λ D overflows, so the
// step is not finite) is rejected without evaluating, the radius shrinks as
// for a rejected step, and max_num_consecutive_invalid_steps of them in a
// row fail the solve with the start kept (Ceres' StepIsInvalid path).
TEST(NativeSolver, InvalidStepsFailTheSolve) {
  NativeLmOptions lm_options;
  lm_options.min_lm_diagonal = lm_options.max_lm_diagonal = 1e308;
  NativeFixture native(MakeData(true), lm_options);
  const std::vector<FrameParameters> start = native.data.frames;
  PhotometricSolveOptions options;
  options.initial_trust_region_radius = 1e-4;
  const PhotometricSolveSummary summary = native.solver->Solve(options);
  EXPECT_EQ(summary.termination_type, ceres::FAILURE) << summary.message;
  EXPECT_FALSE(summary.IsSolutionUsable());
  EXPECT_EQ(summary.num_successful_iterations, 0);
  EXPECT_EQ(summary.num_residual_evaluations, 0);
  EXPECT_EQ(native.data.frames, start);
  // Iterations 1-4 are recorded; the fifth invalid step ends the solve.
  ASSERT_EQ(summary.iterations.size(),
            static_cast<size_t>(lm_options.max_num_consecutive_invalid_steps));
  double radius = options.initial_trust_region_radius;
  double decrease_factor = 2.0;
  for (size_t k = 1; k < summary.iterations.size(); ++k) {
    radius /= decrease_factor;
    decrease_factor *= 2.0;
    EXPECT_FALSE(summary.iterations[k].successful);
    EXPECT_EQ(summary.iterations[k].cost, summary.iterations[0].cost);
    EXPECT_DOUBLE_EQ(summary.iterations[k].trust_region_radius, radius)
        << "iteration " << k;
  }
}

TEST(NativeLmOptions, CheckNamesTheRejectedField) {
  std::string why;
  EXPECT_TRUE(NativeLmOptions().Check(&why)) << why;
  NativeLmOptions options;
  options.min_lm_diagonal = 0.0;
  EXPECT_TRUE(test_support::CheckRejects(options, "min_lm_diagonal", 0.0));
  options = NativeLmOptions();
  options.max_lm_diagonal = 1e-7;
  EXPECT_TRUE(test_support::CheckRejects(options, "max_lm_diagonal"));
  options = NativeLmOptions();
  options.min_relative_decrease = -1.0;
  EXPECT_TRUE(
      test_support::CheckRejects(options, "min_relative_decrease", -1.0));
  options = NativeLmOptions();
  options.max_num_consecutive_invalid_steps = 0;
  EXPECT_TRUE(test_support::CheckRejects(
      options, "max_num_consecutive_invalid_steps", 0));
}

TEST(NativeSolver, RejectsInconsistentDataAndOptions) {
  PhotometricProblemData data = MakeData(false);
  data.observations[3].host = data.observations[3].target;
  EXPECT_THROW(
      PhotometricProblem(data, ImagePointers(Tiny()), PhotometricOptions(),
                         kMinInvDist, PhotometricSolver::kNative),
      std::invalid_argument);
  EXPECT_THROW(
      PhotometricProblem(MakeData(false), ImagePointers(Tiny()),
                         PhotometricOptions(), 0.0, PhotometricSolver::kNative),
      std::invalid_argument);
  NativeLmOptions lm_options;
  lm_options.min_trust_region_radius = 0.0;
  EXPECT_THROW(NativeFixture(MakeData(false), lm_options),
               std::invalid_argument);
  NativeFixture native(MakeData(false));
  PhotometricSolveOptions options;
  options.max_iterations = 0;
  EXPECT_THROW(native.solver->Solve(options), std::invalid_argument);
}

INSTANTIATE_TEST_SUITE_P(CentralAndPenalised, NativeSolverSystem,
                         ::testing::Bool());
INSTANTIATE_TEST_SUITE_P(CentralAndPenalised, NativeSolverVsCeres,
                         ::testing::Combine(::testing::Bool(),
                                            ::testing::Values(1e4, 1e12)));

}  // namespace
}  // namespace dpba
