#include "common/photometric/photometric_problem.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <ceres/manifold.h>
#include <ceres/sized_cost_function.h>
#include <gtest/gtest.h>

#include "common/geometry/geometry.h"
#include "common/geometry/image.h"
#include "common/photometric/frame_manifold.h"
#include "common/photometric/photometric_residual.h"
#include "common/stages/pba.h"
#include "tests/support/solvers.h"
#include "tests/support/tiny_scene.h"

namespace dpba {
namespace {

using test_support::TinyScene;

// Costs of the same terms summed in a different order.
constexpr double kCostRelTol = 1e-9;
// Penalty Jacobians: analytic against autodiff (both exact).
constexpr double kJacobianTol = 1e-9;
// Analytic and autodiff paths after the same LM iterations: their Jacobians
// differ by float rounding of the image gradient path only.
constexpr double kPathCostRelTol = 1e-4;
// A trust-region radius read back from Ceres.
constexpr double kRadiusRelTol = 1e-12;

// The tiny scene at ground truth, generated once.
const TinyScene& Tiny() {
  static const TinyScene* scene = [] {
    auto* s = new TinyScene(test_support::MakeTinyScene(3));
    test_support::SetGroundTruthState(&s->synthetic);
    return s;
  }();
  return *scene;
}

FrameParameters Perturb(const FrameParameters& frame, double rotation_rad,
                        double translation, double brightness,
                        std::mt19937* rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  SE3 pose = CamFromWorld(frame);
  const Vec3 omega(normal(*rng), normal(*rng), normal(*rng));
  const Vec3 dt(normal(*rng), normal(*rng), normal(*rng));
  pose = SE3(ExpSO3(rotation_rad * omega) * pose.rotation,
             pose.translation + translation * dt);
  return ToFrameParameters(pose, frame[7] + 0.01 * brightness * normal(*rng),
                           frame[8] + brightness * normal(*rng));
}

// Frames [first, first + count) of the tiny map with the points hosted there
// and their observations inside the range, local indices from 0.
struct Subset {
  PhotometricProblemData data;
  std::vector<const Image*> images;
};

Subset MakeSubset(int first, int count) {
  const TinyScene& tiny = Tiny();
  const PhotometricProblemData all =
      MakeCentralProblemData(tiny.synthetic.map, tiny.images);
  Subset subset;
  subset.data.camera = all.camera;
  for (int i = first; i < first + count; ++i) {
    subset.data.frames.push_back(all.frames[i]);
    subset.images.push_back(&tiny.images[i]);
  }
  std::vector<int64_t> local_point(all.inv_dist.size(), -1);
  for (const PhotometricObservation& obs : all.observations) {
    if (obs.host < first || obs.host >= first + count || obs.target < first ||
        obs.target >= first + count) {
      continue;
    }
    if (local_point[obs.point] < 0) {
      local_point[obs.point] =
          static_cast<int64_t>(subset.data.inv_dist.size());
      subset.data.point_hosts.push_back(obs.host - first);
      subset.data.patches.push_back(all.patches[obs.point]);
      subset.data.inv_dist.push_back(all.inv_dist[obs.point]);
    }
    subset.data.observations.push_back(
        {obs.host - first, local_point[obs.point], obs.target - first, 1.0});
  }
  return subset;
}

// Perturbs the state (inside the photometric basin), sets weights 1, 1/2 or
// 1/3 and penalties on every other frame towards perturbed targets.
void MakeLocalProblem(Subset* subset, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> copies(1, 3);
  std::normal_distribution<double> normal(0.0, 1.0);
  PhotometricProblemData& data = subset->data;
  for (FrameParameters& frame : data.frames) {
    frame = Perturb(frame, 3e-4, 2e-3, 0.3, &rng);
  }
  for (double& d : data.inv_dist) d *= std::exp(0.01 * normal(rng));
  for (PhotometricObservation& obs : data.observations) {
    obs.weight = 1.0 / copies(rng);
  }
  for (int64_t i = 0; i < static_cast<int64_t>(data.frames.size()); i += 2) {
    FramePenalty penalty;
    penalty.frame = i;
    penalty.global = Perturb(data.frames[i], 1e-3, 5e-3, 1.0, &rng);
    penalty.rho = {1e5 * (1.0 + i), 2e5, 3e4, 100.0};
    data.penalties.push_back(penalty);
  }
}

// Eq. (8) straight from the rotation matrices.
double PenaltyByHand(const std::vector<FramePenalty>& penalties,
                     const std::vector<FrameParameters>& frames) {
  double cost = 0.0;
  for (const FramePenalty& p : penalties) {
    const FrameParameters& local = frames[p.frame];
    const Mat3 R_global = CamFromWorld(p.global).RotationMatrix();
    const Mat3 R_local = CamFromWorld(local).RotationMatrix();
    const Vec3 t_global = CamFromWorld(p.global).translation;
    const Vec3 t_local = CamFromWorld(local).translation;
    cost += 0.5 * p.rho.rotation * (R_global - R_local).squaredNorm() +
            0.5 * p.rho.translation * (t_global - t_local).squaredNorm() +
            0.5 * p.rho.a * std::pow(p.global[7] - local[7], 2) +
            0.5 * p.rho.b * std::pow(p.global[8] - local[8], 2);
  }
  return cost;
}

double PhotometricByHand(const Subset& subset,
                         const std::vector<FrameParameters>& frames,
                         const std::vector<double>& inv_dist) {
  return EvaluatePhotometricCost(subset.data.camera, subset.images, frames,
                                 subset.data.patches, inv_dist,
                                 subset.data.observations, PhotometricOptions())
      .cost;
}

void ExpectRelNear(double actual, double expected, double rel_tol) {
  EXPECT_NEAR(actual, expected, rel_tol * std::abs(expected));
}

// The behaviour every solver shares, on both.
class PhotometricProblemSolvers
    : public ::testing::TestWithParam<PhotometricSolver> {};

// Σ f² of the solver's terms at the current state: Ceres' own evaluation
// of its blocks, or EvaluateCost for the native solver (which evaluates
// the same terms itself and reports them in its records).
double SolverCost(PhotometricProblem& problem) {
  return problem.solver() == PhotometricSolver::kCeres
             ? 2.0 * problem.EvaluateCeresCost()
             : problem.EvaluateCost().Total();
}

TEST_P(PhotometricProblemSolvers, WeightedPenalisedCostMatchesTermsByHand) {
  Subset subset = MakeSubset(10, 8);
  MakeLocalProblem(&subset, 1);
  ASSERT_GT(subset.data.observations.size(), 300u);
  const Subset reference = subset;
  PhotometricProblem problem(subset.data, subset.images, PhotometricOptions(),
                             1e-6, GetParam());

  const double photometric = PhotometricByHand(reference, reference.data.frames,
                                               reference.data.inv_dist);
  const double penalty =
      PenaltyByHand(reference.data.penalties, reference.data.frames);
  ASSERT_GT(penalty, 1e-3 * photometric);  // far above the tolerance
  ExpectRelNear(SolverCost(problem), photometric + penalty, kCostRelTol);
  const PhotometricCost cost = problem.EvaluateCost();
  ExpectRelNear(cost.photometric, photometric, kCostRelTol);
  ExpectRelNear(cost.penalty, penalty, kCostRelTol);

  PhotometricSolveOptions options;
  options.max_iterations = 3;
  const PhotometricSolveSummary summary = problem.Solve(options);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
  ExpectRelNear(summary.initial_photometric_cost, photometric, kCostRelTol);
  ExpectRelNear(summary.initial_penalty_cost, penalty, kCostRelTol);
  ExpectRelNear(summary.iterations.front().cost, photometric + penalty,
                kCostRelTol);

  const double final_photometric =
      PhotometricByHand(reference, problem.frames(), problem.inv_dist());
  const double final_penalty =
      PenaltyByHand(reference.data.penalties, problem.frames());
  ExpectRelNear(summary.final_photometric_cost, final_photometric, 1e-7);
  ExpectRelNear(summary.final_penalty_cost, final_penalty, kCostRelTol);
  ExpectRelNear(summary.iterations.back().cost,
                final_photometric + final_penalty, 1e-7);
  ExpectRelNear(SolverCost(problem), final_photometric + final_penalty,
                kCostRelTol);
  EXPECT_LT(final_photometric + final_penalty, photometric + penalty);
}

TEST_P(PhotometricProblemSolvers, PenaltyUpdatesApplyWithoutRebuilding) {
  Subset subset = MakeSubset(4, 8);
  MakeLocalProblem(&subset, 2);
  PhotometricProblem problem(subset.data, subset.images, PhotometricOptions(),
                             1e-6, GetParam());
  const double photometric = problem.EvaluateCost().photometric;

  std::mt19937 rng(5);
  std::vector<FramePenalty> updated = problem.penalties();
  for (size_t k = 0; k < updated.size(); ++k) {
    updated[k].global = Perturb(updated[k].global, 2e-3, 1e-2, 2.0, &rng);
    updated[k].rho = {5e4, 1e3, 7e2, 3.0 * (k + 1)};
    problem.SetPenalty(k, updated[k].global, updated[k].rho);
  }
  const double penalty = PenaltyByHand(updated, problem.frames());
  ExpectRelNear(SolverCost(problem), photometric + penalty, kCostRelTol);

  // Doubling every weight doubles the penalty.
  problem.SetPenaltyWeights({1e5, 2e3, 1.4e3, 6.0});
  for (FramePenalty& p : updated) p.rho = {1e5, 2e3, 1.4e3, 6.0};
  const double penalty_2 = PenaltyByHand(updated, problem.frames());
  ExpectRelNear(SolverCost(problem), photometric + penalty_2, kCostRelTol);

  // A solve sees the new penalties: with huge ρ the frames move towards the
  // targets.
  problem.SetPenaltyWeights({1e9, 1e9, 1e9, 1e9});
  PhotometricSolveOptions options;
  options.max_iterations = 5;
  const PhotometricSolveSummary summary = problem.Solve(options);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
  for (FramePenalty& p : updated) p.rho = {1e9, 1e9, 1e9, 1e9};
  ExpectRelNear(summary.initial_penalty_cost,
                PenaltyByHand(updated, subset.data.frames), kCostRelTol);
  EXPECT_LT(summary.final_penalty_cost, 0.01 * summary.initial_penalty_cost);
}

TEST(PhotometricProblem, PenaltyJacobianMatchesAutodiff) {
  std::mt19937 rng(9);
  FramePenalty penalty;
  penalty.global =
      Perturb(ToFrameParameters(SE3(), 0.1, 2.0), 0.3, 0.5, 1.0, &rng);
  penalty.rho = {3.0, 5.0, 7.0, 11.0};
  const FrameParameters x = Perturb(penalty.global, 0.2, 0.3, 1.0, &rng);
  std::unique_ptr<ceres::CostFunction> analytic(CreateFramePenaltyCostFunction(
      &penalty, PhotometricJacobians::kAnalytic));
  std::unique_ptr<ceres::CostFunction> autodiff(CreateFramePenaltyCostFunction(
      &penalty, PhotometricJacobians::kAutodiff));
  const double* parameters[] = {x.data()};
  double r_analytic[kPenaltyResiduals], r_autodiff[kPenaltyResiduals];
  double J_analytic[kPenaltyResiduals * kFrameAmbientSize];
  double J_ambient[kPenaltyResiduals * kFrameAmbientSize];
  double* jacobian_analytic[] = {J_analytic};
  double* jacobian_autodiff[] = {J_ambient};
  ASSERT_TRUE(analytic->Evaluate(parameters, r_analytic, jacobian_analytic));
  ASSERT_TRUE(autodiff->Evaluate(parameters, r_autodiff, jacobian_autodiff));

  double cost = 0.0;
  for (int k = 0; k < kPenaltyResiduals; ++k) {
    EXPECT_NEAR(r_analytic[k], r_autodiff[k], kJacobianTol);
    cost += r_analytic[k] * r_analytic[k];
  }
  EXPECT_NEAR(cost, FramePenaltyCost(penalty, x), kJacobianTol);
  EXPECT_NEAR(cost, PenaltyByHand({penalty}, {x}), kJacobianTol);

  // Autodiff's tangent Jacobian; TrueFrameManifold's rotation tangent is
  // half FrameManifold's.
  TrueFrameManifold manifold;
  Eigen::Matrix<double, kFrameAmbientSize, kFrameTangentSize, Eigen::RowMajor>
      plus_jacobian;
  manifold.PlusJacobian(x.data(), plus_jacobian.data());
  const Eigen::Matrix<double, kPenaltyResiduals, kFrameTangentSize> J_tangent =
      Eigen::Map<Eigen::Matrix<double, kPenaltyResiduals, kFrameAmbientSize,
                               Eigen::RowMajor>>(J_ambient) *
      plus_jacobian;
  const Eigen::Map<Eigen::Matrix<double, kPenaltyResiduals, kFrameAmbientSize,
                                 Eigen::RowMajor>>
      J(J_analytic);
  for (int r = 0; r < kPenaltyResiduals; ++r) {
    for (int c = 0; c < kFrameTangentSize; ++c) {
      const double expected = c < 3 ? 0.5 * J_tangent(r, c) : J_tangent(r, c);
      EXPECT_NEAR(J(r, c), expected, kJacobianTol) << r << ", " << c;
    }
    EXPECT_EQ(J(r, 8), 0.0);
  }
}

TEST_P(PhotometricProblemSolvers, StopsAfterMaxSuccessfulIterations) {
  Subset subset = MakeSubset(0, 10);
  MakeLocalProblem(&subset, 3);
  PhotometricSolveOptions options;
  options.max_iterations = 10;

  // Without the limit more than 2 steps succeed from this state.
  PhotometricProblem unlimited(subset.data, subset.images, PhotometricOptions(),
                               1e-6, GetParam());
  ASSERT_GT(unlimited.Solve(options).num_successful_iterations, 2);

  PhotometricProblem problem(subset.data, subset.images, PhotometricOptions(),
                             1e-6, GetParam());
  options.max_successful_iterations = 2;
  const PhotometricSolveSummary summary = problem.Solve(options);
  EXPECT_EQ(summary.termination_type, ceres::USER_SUCCESS);
  EXPECT_EQ(summary.num_successful_iterations, 2);
  ASSERT_EQ(summary.iterations.size(),
            static_cast<size_t>(summary.num_iterations) + 1);
  EXPECT_TRUE(summary.iterations.back().successful);
  int successful = 0;
  for (const PhotometricIterationRecord& record : summary.iterations) {
    successful += record.successful;
  }
  EXPECT_EQ(successful, 2);
  // The problem's state is the last accepted one.
  ExpectRelNear(problem.EvaluateCost().Total(), summary.iterations.back().cost,
                1e-7);
}

TEST_P(PhotometricProblemSolvers, HonoursInitialTrustRegionRadius) {
  Subset subset = MakeSubset(0, 10);
  MakeLocalProblem(&subset, 4);
  for (double radius : {1e4, 1e2}) {
    PhotometricProblem problem(subset.data, subset.images, PhotometricOptions(),
                               1e-6, GetParam());
    PhotometricSolveOptions options;
    options.max_iterations = 1;
    options.initial_trust_region_radius = radius;
    const PhotometricSolveSummary summary = problem.Solve(options);
    ASSERT_EQ(summary.iterations.size(), 2u);
    ExpectRelNear(summary.iterations[0].trust_region_radius, radius,
                  kRadiusRelTol);
    ASSERT_TRUE(summary.iterations[1].successful);
    ExpectRelNear(summary.last_successful_lambda, 1.0 / radius, kRadiusRelTol);
    ExpectRelNear(summary.min_successful_lambda, 1.0 / radius, kRadiusRelTol);
  }
}

TEST_P(PhotometricProblemSolvers, InverseDistancesStayAtTheMinimum) {
  Subset subset = MakeSubset(0, 10);
  MakeLocalProblem(&subset, 6);
  // The median: the nearer half of the points start at the minimum, and LM
  // keeps pulling them below it.
  std::vector<double> sorted = subset.data.inv_dist;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2,
                   sorted.end());
  const double min_inv_dist = sorted[sorted.size() / 2];
  PhotometricProblem problem(subset.data, subset.images, PhotometricOptions(),
                             min_inv_dist, GetParam());
  PhotometricSolveOptions options;
  options.max_iterations = 5;
  const PhotometricSolveSummary summary = problem.Solve(options);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
  EXPECT_LT(summary.final_photometric_cost, summary.initial_photometric_cost);
  int num_at_minimum = 0;
  for (double d : problem.inv_dist()) {
    ASSERT_GE(d, min_inv_dist);
    num_at_minimum += d == min_inv_dist;
  }
  EXPECT_GT(num_at_minimum, 10);
}

TEST(PhotometricProblem, AnalyticAndAutodiffReachTheSameCost) {
  Subset subset = MakeSubset(20, 6);
  MakeLocalProblem(&subset, 5);
  PhotometricSolveOptions options;
  options.max_iterations = 6;
  double final_cost[2];
  int k = 0;
  for (PhotometricJacobians jacobians :
       {PhotometricJacobians::kAnalytic, PhotometricJacobians::kAutodiff}) {
    PhotometricOptions photometric;
    photometric.jacobians = jacobians;
    PhotometricProblem problem(subset.data, subset.images, photometric, 1e-6,
                               PhotometricSolver::kCeres);
    const PhotometricSolveSummary summary = problem.Solve(options);
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
    EXPECT_LT(summary.final_photometric_cost,
              0.9 * summary.initial_photometric_cost);
    final_cost[k++] =
        summary.final_photometric_cost + summary.final_penalty_cost;
  }
  ExpectRelNear(final_cost[1], final_cost[0], kPathCostRelTol);
}

TEST_P(PhotometricProblemSolvers, RecordsCountPenaltiesOfConstantFramesOnce) {
  Subset subset = MakeSubset(12, 8);
  MakeLocalProblem(&subset, 6);
  subset.data.constant_frames = {0, 3};  // frame 0 has a penalty
  PhotometricProblem problem(subset.data, subset.images, PhotometricOptions(),
                             1e-6, GetParam());
  const PhotometricCost initial = problem.EvaluateCost();
  PhotometricSolveOptions options;
  options.max_iterations = 3;
  const PhotometricSolveSummary summary = problem.Solve(options);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
  ExpectRelNear(summary.iterations.front().cost, initial.Total(), kCostRelTol);
  ExpectRelNear(summary.initial_photometric_cost, initial.photometric,
                kCostRelTol);
  ExpectRelNear(summary.iterations.back().cost, problem.EvaluateCost().Total(),
                1e-7);
}

TEST_P(PhotometricProblemSolvers,
       SetStateRewritesVariablesAndConstantFramesStay) {
  Subset subset = MakeSubset(12, 8);
  const std::vector<FrameParameters> truth = subset.data.frames;
  const std::vector<double> inv_dist_truth = subset.data.inv_dist;
  MakeLocalProblem(&subset, 6);
  subset.data.constant_frames = {0, 3};
  PhotometricProblem problem(subset.data, subset.images, PhotometricOptions(),
                             1e-6, GetParam());
  PhotometricSolveOptions options;
  options.max_iterations = 3;
  problem.Solve(options);
  for (int64_t i : subset.data.constant_frames) {
    EXPECT_EQ(problem.frames()[i], subset.data.frames[i]);
  }
  EXPECT_NE(problem.frames()[1], subset.data.frames[1]);

  problem.SetState(truth, inv_dist_truth);
  EXPECT_EQ(problem.inv_dist(), inv_dist_truth);
  const double expected = PhotometricByHand(subset, truth, inv_dist_truth) +
                          PenaltyByHand(subset.data.penalties, truth);
  ExpectRelNear(SolverCost(problem), expected, kCostRelTol);

  // Positive inverse distances below the bound are raised to it and counted.
  EXPECT_EQ(problem.num_inv_dist_raised(), 0);
  std::vector<double> tiny(inv_dist_truth.size(), 1e-9);
  problem.SetState(truth, tiny);
  for (double d : problem.inv_dist()) EXPECT_EQ(d, 1e-6);
  EXPECT_EQ(problem.num_inv_dist_raised(),
            static_cast<int64_t>(inv_dist_truth.size()));
  // A negative or non-finite one is an error naming the point, and the
  // state stays as it was.
  for (double bad : {-1.0, std::nan(""), 0.0}) {
    std::vector<double> state = inv_dist_truth;
    state[2] = bad;
    try {
      problem.SetState(truth, state);
      ADD_FAILURE() << "accepted inverse distance " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("point 2: inverse distance"),
                std::string::npos)
          << e.what();
    }
    for (double d : problem.inv_dist()) EXPECT_EQ(d, 1e-6);
  }
  EXPECT_THROW(problem.SetState(truth, {}), std::invalid_argument);
}

// Residuals all 1 and zero Jacobians, over a photometric block's blocks.
class UnitResidualCost final
    : public ceres::SizedCostFunction<kPatternSize, kFrameAmbientSize,
                                      kFrameAmbientSize, 1> {
 public:
  bool Evaluate(double const* const*, double* residuals,
                double** jacobians) const override {
    std::fill(residuals, residuals + kPatternSize, 1.0);
    if (jacobians == nullptr) return true;
    const std::vector<int32_t>& sizes = parameter_block_sizes();
    for (size_t block = 0; block < sizes.size(); ++block) {
      if (jacobians[block] == nullptr) continue;
      std::fill(jacobians[block],
                jacobians[block] + kPatternSize * sizes[block], 0.0);
    }
    return true;
  }
};

TEST(PhotometricProblem, ReplacementCostFunctionsServeEveryObservation) {
  Subset subset = MakeSubset(2, 6);
  subset.data.penalties.clear();
  std::vector<PhotometricObservation> seen;
  const PhotometricCostFactory make_cost =
      [&seen](const PhotometricObservation& observation) {
        seen.push_back(observation);
        return std::make_unique<UnitResidualCost>();
      };
  PhotometricProblem problem(subset.data, subset.images, PhotometricOptions(),
                             1e-6, PhotometricSolver::kCeres, make_cost);
  const size_t num_observations = subset.data.observations.size();
  ASSERT_EQ(seen.size(), num_observations);
  for (size_t n = 0; n < num_observations; ++n) {
    EXPECT_EQ(seen[n].point, subset.data.observations[n].point);
    EXPECT_EQ(seen[n].target, subset.data.observations[n].target);
  }
  // Ceres' cost is ½ Σ f², 8 unit residuals per block.
  EXPECT_DOUBLE_EQ(problem.EvaluateCeresCost(), 4.0 * num_observations);

  PhotometricOptions autodiff;
  autodiff.jacobians = PhotometricJacobians::kAutodiff;
  EXPECT_THROW(PhotometricProblem(subset.data, subset.images, autodiff, 1e-6,
                                  PhotometricSolver::kCeres, make_cost),
               std::invalid_argument);
}

// The native solver evaluates the analytic residual itself: no other
// Jacobians, no replacement cost functions, no Ceres problem.
TEST(PhotometricProblem, NativeSolverNeedsTheAnalyticResidual) {
  Subset subset = MakeSubset(2, 6);
  PhotometricOptions autodiff;
  autodiff.jacobians = PhotometricJacobians::kAutodiff;
  EXPECT_THROW(PhotometricProblem(subset.data, subset.images, autodiff, 1e-6,
                                  PhotometricSolver::kNative),
               std::invalid_argument);
  EXPECT_THROW(
      PhotometricProblem(subset.data, subset.images, PhotometricOptions(), 1e-6,
                         PhotometricSolver::kNative,
                         [](const PhotometricObservation&) {
                           return std::make_unique<UnitResidualCost>();
                         }),
      std::invalid_argument);
  PhotometricProblem native(subset.data, subset.images, PhotometricOptions(),
                            1e-6, PhotometricSolver::kNative);
  EXPECT_THROW(native.EvaluateCeresCost(), std::logic_error);
  EXPECT_GT(native.structure_seconds(), 0.0);
}

// A residual whose evaluation always fails, so that Ceres' solve fails.
class FailingCost final
    : public ceres::SizedCostFunction<kPatternSize, kFrameAmbientSize,
                                      kFrameAmbientSize, 1> {
 public:
  bool Evaluate(double const* const*, double*, double**) const override {
    return false;
  }
};

TEST(PhotometricProblem, FailedSolveIsNotUsableAndKeepsTheStart) {
  Subset subset = MakeSubset(2, 6);
  subset.data.penalties.clear();
  const std::vector<FrameParameters> start = subset.data.frames;
  PhotometricProblem problem(subset.data, subset.images, PhotometricOptions(),
                             1e-6, PhotometricSolver::kCeres,
                             [](const PhotometricObservation&) {
                               return std::make_unique<FailingCost>();
                             });
  PhotometricSolveOptions options;
  options.max_iterations = 3;
  const PhotometricSolveSummary summary = problem.Solve(options);
  EXPECT_EQ(summary.termination_type, ceres::FAILURE);
  EXPECT_FALSE(summary.IsSolutionUsable());
  EXPECT_FALSE(summary.message.empty());
  EXPECT_EQ(summary.num_successful_iterations, 0);
  EXPECT_EQ(problem.frames(), start);

  PhotometricSolveSummary user_failure;
  user_failure.termination_type = ceres::USER_FAILURE;
  EXPECT_FALSE(user_failure.IsSolutionUsable());
  user_failure.termination_type = ceres::USER_SUCCESS;
  EXPECT_TRUE(user_failure.IsSolutionUsable());
}

TEST_P(PhotometricProblemSolvers, FinalCostIsTheCostOfTheStateKept) {
  Subset subset = MakeSubset(12, 8);
  MakeLocalProblem(&subset, 6);
  PhotometricProblem problem(subset.data, subset.images, PhotometricOptions(),
                             1e-6, GetParam());
  PhotometricSolveOptions options;
  options.max_iterations = 6;
  const PhotometricSolveSummary summary = problem.Solve(options);
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
  const PhotometricCost kept = problem.EvaluateCost();
  ExpectRelNear(summary.final_photometric_cost, kept.photometric, kCostRelTol);
  ExpectRelNear(summary.final_penalty_cost, kept.penalty, kCostRelTol);
  ExpectRelNear(summary.iterations.back().cost, kept.Total(), kCostRelTol);
}

TEST_P(PhotometricProblemSolvers, RejectsInconsistentData) {
  Subset subset = MakeSubset(0, 5);
  Subset bad_host = subset;
  bad_host.data.observations[0].host =
      (bad_host.data.observations[0].host + 1) % 5;
  EXPECT_THROW(PhotometricProblem(bad_host.data, bad_host.images,
                                  PhotometricOptions(), 1e-6, GetParam()),
               std::invalid_argument);
  Subset bad_weight = subset;
  bad_weight.data.observations[0].weight = 0.0;
  EXPECT_THROW(PhotometricProblem(bad_weight.data, bad_weight.images,
                                  PhotometricOptions(), 1e-6, GetParam()),
               std::invalid_argument);
  Subset repeated = subset;
  const FramePenalty twice{1, ToFrameParameters(SE3(), 0.0, 0.0), {}};
  repeated.data.penalties = {twice, twice};
  EXPECT_THROW(PhotometricProblem(repeated.data, repeated.images,
                                  PhotometricOptions(), 1e-6, GetParam()),
               std::invalid_argument);
  // A NaN frame (Ceres' manifold check would abort the process on it) or a
  // NaN global of a penalty.
  Subset nan_frame = subset;
  nan_frame.data.frames[2][0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(PhotometricProblem(nan_frame.data, nan_frame.images,
                                  PhotometricOptions(), 1e-6, GetParam()),
               std::invalid_argument);
  Subset nan_global = subset;
  FramePenalty penalty{1, ToFrameParameters(SE3(), 0.0, 0.0), {}};
  penalty.global[5] = std::numeric_limits<double>::infinity();
  nan_global.data.penalties = {penalty};
  EXPECT_THROW(PhotometricProblem(nan_global.data, nan_global.images,
                                  PhotometricOptions(), 1e-6, GetParam()),
               std::invalid_argument);
  PhotometricProblem problem(subset.data, subset.images, PhotometricOptions(),
                             1e-6, GetParam());
  std::vector<FrameParameters> frames = problem.frames();
  frames[0][3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(problem.SetState(frames, problem.inv_dist()),
               std::invalid_argument);
}

INSTANTIATE_TEST_SUITE_P(NativeAndCeres, PhotometricProblemSolvers,
                         test_support::BothSolvers(), test_support::SolverName);

}  // namespace
}  // namespace dpba
