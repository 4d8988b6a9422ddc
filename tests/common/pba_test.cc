#include "common/stages/pba.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "common/geometry/geometry.h"
#include "common/geometry/image.h"
#include "common/map/evaluation.h"
#include "common/map/map.h"
#include "common/stages/augmentation.h"
#include "common/synth/scene_generator.h"
#include "tests/support/check_message.h"
#include "tests/support/solvers.h"
#include "tests/support/tiny_scene.h"

namespace dpba {
namespace {

using test_support::CheckRejects;
using test_support::MakeTinyScene;
using test_support::TinyScene;

// Costs may not rise between iterations beyond summation rounding.
constexpr double kMonotoneRelTol = 1e-12;
// The record's cost and an independent evaluation at the callback's state.
constexpr double kStateCostRelTol = 1e-7;
// From a GT-perturbed init, pba must bring these below this fraction of
// the perturbed values.
constexpr double kGtInitErrorRatio = 0.5;
// From the odometry init, the rotation RPE must fall below this fraction, the
// translation RPE (already near the scene's floor of ~3 mm) must not grow,
// and the cost must fall below kOdometryCostRatio of the initial one.
constexpr double kOdometryRotationRpeRatio = 0.8;
constexpr double kOdometryTranslationRpeRatio = 1.0;
constexpr double kOdometryCostRatio = 0.5;
// Final costs after the same iterations with exact and CG Schur steps.
constexpr double kSolverPathRelTol = 0.02;
// m: the ATE the pyramid reaches from a start several pixels off, about
// what pba reaches from a sub-pixel start on this scene (5 mm; the cost's
// minimum lies some mm from the ground truth at 160x120).
constexpr double kPyramidAte = 0.01;

// Ground truth with independent per-frame noise of `rotation_rad`,
// `translation` (m, per axis) and relative depth noise `inv_dist_rel`.
void SetPerturbedGroundTruth(const synth::SyntheticMap& synthetic,
                             double rotation_rad, double translation,
                             double inv_dist_rel, unsigned seed, Map* map) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (size_t i = 0; i < map->frames.size(); ++i) {
    const SE3& truth = synthetic.cam_from_world_true[i];
    const Vec3 omega(normal(rng), normal(rng), normal(rng));
    const Vec3 dt(normal(rng), normal(rng), normal(rng));
    map->frames[i].cam_from_world =
        i == 0 ? truth
               : SE3(ExpSO3(rotation_rad * omega) * truth.rotation,
                     truth.translation + translation * dt);
    map->frames[i].a = synthetic.a_true[i];
    map->frames[i].b = synthetic.b_true[i];
  }
  for (size_t q = 0; q < map->points.size(); ++q) {
    map->points[q].inv_dist_host =
        synthetic.inv_dist_true[q] * std::exp(inv_dist_rel * normal(rng));
  }
}

// Relative pose error between consecutive keyframes (map order): RMS of the
// rotation angle (rad) and of the translation (in the ground truth's units,
// the estimate scaled by `scale`) of T_{k+1} T_k⁻¹.
struct Rpe {
  double rotation = 0.0;
  double translation = 0.0;
};

Rpe ComputeRpe(const Map& map, const std::vector<SE3>& cam_from_world_true,
               double scale) {
  Rpe rpe;
  const size_t n = map.frames.size() - 1;
  for (size_t k = 0; k < n; ++k) {
    const SE3 rel = map.frames[k + 1].cam_from_world *
                    map.frames[k].cam_from_world.Inverse();
    const SE3 rel_true =
        cam_from_world_true[k + 1] * cam_from_world_true[k].Inverse();
    rpe.rotation +=
        LogSO3(rel.rotation * rel_true.rotation.conjugate()).squaredNorm();
    rpe.translation +=
        (scale * rel.translation - rel_true.translation).squaredNorm();
  }
  rpe.rotation = std::sqrt(rpe.rotation / n);
  rpe.translation = std::sqrt(rpe.translation / n);
  return rpe;
}

double Ate(const Map& map, double* scale) {
  const AteResult ate =
      ComputeAte(map.groundtruth, FrameTrajectory(map), AteOptions());
  *scale = ate.groundtruth_from_estimate.scale;
  return ate.rmse;
}

void ExpectNonIncreasingCosts(const PhotometricSolveSummary& summary) {
  ASSERT_FALSE(summary.iterations.empty());
  for (size_t k = 1; k < summary.iterations.size(); ++k) {
    EXPECT_LE(summary.iterations[k].cost,
              summary.iterations[k - 1].cost * (1.0 + kMonotoneRelTol))
        << "iteration " << k;
  }
}

TEST(Pba, ConvergesFromPerturbedGroundTruth) {
  TinyScene scene = MakeTinyScene(11);
  Map& map = scene.synthetic.map;
  // The cost's minimum on this scene lies ~7 mm (ATE) from ground truth
  // (rendering at 160x120), so the noise must be well above that while
  // staying inside the basin: 1 cm per axis, 0.1 deg, 5% depth (~0.4 px).
  SetPerturbedGroundTruth(scene.synthetic, 1.7e-3, 1e-2, 0.05, 1, &map);
  // Without observations across loop edges the scale drifts along the path
  // (docs/design.md "Measured behaviour"), so add them as the pipeline does.
  ASSERT_GT(AugmentMap(AugmentationOptions(), &map).num_added, 0);
  double scale = 1.0;
  const double ate_before = Ate(map, &scale);
  const Rpe rpe_before =
      ComputeRpe(map, scene.synthetic.cam_from_world_true, scale);

  const PbaResult result =
      RunPba(PbaOptions(), PhotometricOptions(), scene.images, &map);
  const PhotometricSolveSummary& summary = result.summary;
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
  EXPECT_EQ(result.num_observations,
            static_cast<int64_t>(map.observations.size()));
  ExpectNonIncreasingCosts(summary);
  EXPECT_LT(summary.final_photometric_cost, summary.initial_photometric_cost);
  EXPECT_EQ(summary.initial_penalty_cost, 0.0);

  const double ate_after = Ate(map, &scale);
  const Rpe rpe_after =
      ComputeRpe(map, scene.synthetic.cam_from_world_true, scale);
  EXPECT_LT(ate_after, kGtInitErrorRatio * ate_before)
      << ate_before << " -> " << ate_after;
  EXPECT_LT(rpe_after.rotation, kGtInitErrorRatio * rpe_before.rotation)
      << rpe_before.rotation << " -> " << rpe_after.rotation;
  EXPECT_LT(rpe_after.translation, kGtInitErrorRatio * rpe_before.translation)
      << rpe_before.translation << " -> " << rpe_after.translation;
}

TEST(Pba, LowersCostAndRpeFromOdometryInit) {
  TinyScene scene = MakeTinyScene(12);
  Map& map = scene.synthetic.map;
  double scale = 1.0;
  Ate(map, &scale);
  const Rpe rpe_before =
      ComputeRpe(map, scene.synthetic.cam_from_world_true, scale);
  const PbaResult result =
      RunPba(PbaOptions(), PhotometricOptions(), scene.images, &map);
  const PhotometricSolveSummary& summary = result.summary;
  ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
  ExpectNonIncreasingCosts(summary);
  EXPECT_LT(summary.final_photometric_cost,
            kOdometryCostRatio * summary.initial_photometric_cost);
  Ate(map, &scale);
  const Rpe rpe_after =
      ComputeRpe(map, scene.synthetic.cam_from_world_true, scale);
  EXPECT_LT(rpe_after.translation,
            kOdometryTranslationRpeRatio * rpe_before.translation)
      << rpe_before.translation << " -> " << rpe_after.translation;
  EXPECT_LT(rpe_after.rotation, kOdometryRotationRpeRatio * rpe_before.rotation)
      << rpe_before.rotation << " -> " << rpe_after.rotation;
}

class PbaSolvers : public ::testing::TestWithParam<PhotometricSolver> {};

TEST_P(PbaSolvers, CallbackSeesEveryIterationAtItsState) {
  TinyScene scene = MakeTinyScene(13);
  Map& map = scene.synthetic.map;
  PbaOptions options;
  options.max_iterations = 4;
  options.lm.solver = GetParam();
  std::vector<PhotometricIterationRecord> seen;
  const PbaResult result =
      RunPba(options, PhotometricOptions(), scene.images, &map,
             [&seen](const PhotometricIterationRecord& record,
                     const PhotometricProblem& problem) {
               seen.push_back(record);
               const double cost = problem.EvaluateCost().Total();
               EXPECT_NEAR(cost, record.cost, kStateCostRelTol * record.cost)
                   << "iteration " << record.iteration;
             });
  const PhotometricSolveSummary& summary = result.summary;
  ASSERT_EQ(seen.size(), summary.iterations.size());
  EXPECT_EQ(summary.num_iterations, options.max_iterations);
  for (size_t k = 0; k < seen.size(); ++k) {
    EXPECT_EQ(seen[k].iteration, static_cast<int>(k));
    if (k > 0) {
      EXPECT_GE(seen[k].time_seconds, seen[k - 1].time_seconds);
    }
  }
  EXPECT_GT(summary.evaluation_seconds, 0.0);
  EXPECT_GT(summary.linear_solver_seconds, 0.0);
  if (GetParam() == PhotometricSolver::kCeres) {
    EXPECT_GT(summary.preprocessor_seconds, 0.0);
    EXPECT_LE(summary.preprocessor_seconds, summary.iterations[0].time_seconds);
    return;
  }
  // The native solver builds its structure with the problem, and splits
  // its linear solver's time.
  EXPECT_EQ(summary.preprocessor_seconds, 0.0);
  EXPECT_GT(summary.schur_seconds, 0.0);
  EXPECT_GT(summary.factorization_seconds, 0.0);
  EXPECT_GT(summary.back_substitution_seconds, 0.0);
  EXPECT_LE(summary.schur_seconds + summary.factorization_seconds +
                summary.back_substitution_seconds,
            summary.linear_solver_seconds);
}

INSTANTIATE_TEST_SUITE_P(NativeAndCeres, PbaSolvers,
                         test_support::BothSolvers(), test_support::SolverName);

TEST(Pba, IterativeSchurLowersCostLikeSparseSchur) {
  TinyScene scene = MakeTinyScene(14);
  PbaOptions options;
  options.max_iterations = 5;
  options.lm.solver = PhotometricSolver::kCeres;
  double final_cost[2];
  int k = 0;
  for (LinearSolver solver :
       {LinearSolver::kSparseSchur, LinearSolver::kIterativeSchur}) {
    Map map = scene.synthetic.map;
    options.lm.linear_system.linear_solver = solver;
    const PbaResult result =
        RunPba(options, PhotometricOptions(), scene.images, &map);
    ASSERT_TRUE(result.summary.IsSolutionUsable()) << result.summary.message;
    ExpectNonIncreasingCosts(result.summary);
    final_cost[k++] = result.summary.final_photometric_cost;
    EXPECT_LT(result.summary.final_photometric_cost,
              kOdometryCostRatio * result.summary.initial_photometric_cost);
  }
  // Inexact (CG) steps take a slightly different path.
  EXPECT_NEAR(final_cost[1], final_cost[0], kSolverPathRelTol * final_cost[0]);
}

TEST(Pba, SparseLibrariesTakeTheSameSteps) {
  TinyScene scene = MakeTinyScene(15);
  PbaOptions options;
  options.max_iterations = 5;
  options.lm.solver = PhotometricSolver::kCeres;
  Map refined[2];
  double final_cost[2];
  int k = 0;
  for (SparseLibrary library :
       {SparseLibrary::kEigen, SparseLibrary::kSuiteSparse}) {
    refined[k] = scene.synthetic.map;
    options.lm.linear_system.sparse_library = library;
    const PbaResult result =
        RunPba(options, PhotometricOptions(), scene.images, &refined[k]);
    ASSERT_TRUE(result.summary.IsSolutionUsable()) << result.summary.message;
    EXPECT_LT(result.summary.final_photometric_cost,
              kOdometryCostRatio * result.summary.initial_photometric_cost);
    final_cost[k++] = result.summary.final_photometric_cost;
  }
  // Both factor the same reduced camera system exactly; only the rounding
  // of the two orderings differs.
  EXPECT_NEAR(final_cost[1], final_cost[0], 1e-9 * final_cost[0]);
  for (size_t i = 0; i < refined[0].frames.size(); ++i) {
    EXPECT_LT((refined[1].frames[i].cam_from_world.translation -
               refined[0].frames[i].cam_from_world.translation)
                  .norm(),
              1e-9);
  }
}

// A start several pixels off (3.4 deg, 8 cm per axis, 15 % depth; f = 100 px
// in the 160x120 images, so 6 px of rotation per axis): the full level
// alone does not come back (measured: 232 mm ATE at the start, 251 mm after
// 60 iterations), coarse to fine over 3 levels does (5.0 mm, as from a
// sub-pixel start: 4.7 mm after 60 iterations from 1.1 deg and 3 cm).
TEST(Pba, PyramidWidensTheBasin) {
  TinyScene scene = MakeTinyScene(16);
  SetPerturbedGroundTruth(scene.synthetic, 6e-2, 8e-2, 0.15, 2,
                          &scene.synthetic.map);
  ASSERT_GT(AugmentMap(AugmentationOptions(), &scene.synthetic.map).num_added,
            0);
  double scale = 1.0;
  const double ate_start = Ate(scene.synthetic.map, &scale);
  Map single = scene.synthetic.map;
  PbaOptions options;
  options.max_iterations = 60;
  ASSERT_TRUE(RunPba(options, PhotometricOptions(), scene.images, &single)
                  .summary.IsSolutionUsable());
  Map pyramid = scene.synthetic.map;
  options.max_iterations = 20;
  options.pyramid.levels = 3;
  options.pyramid.coarse_max_iterations = 20;
  const PbaResult result =
      RunPba(options, PhotometricOptions(), scene.images, &pyramid);
  ASSERT_TRUE(result.summary.IsSolutionUsable());
  ASSERT_EQ(result.coarse_levels.size(), 2u);
  EXPECT_EQ(result.coarse_levels[0].level, 2);
  EXPECT_EQ(result.coarse_levels[1].level, 1);
  EXPECT_GT(Ate(single, &scale), 0.5 * ate_start);
  EXPECT_LT(Ate(pyramid, &scale), kPyramidAte);
}

// An occluder: frame `occluded`'s image black. At the ground truth the
// re-association drops the observations that involve it (as host or target)
// and keeps the others.
TEST(Pba, ReassociationDropsObservationsThatDisagree) {
  TinyScene scene = MakeTinyScene(17);
  test_support::SetGroundTruthState(&scene.synthetic);
  Map& map = scene.synthetic.map;
  const size_t occluded = map.frames.size() / 2;
  scene.images[occluded] =
      Image(cv::Mat::zeros(scene.synthetic.images[occluded].size(), CV_8UC1));
  const FrameId occluded_id = map.frames[occluded].id;
  const auto involves_occluded = [&](const Observation& observation) {
    return observation.target == occluded_id ||
           map.PointById(observation.point).host == occluded_id;
  };
  const std::vector<Observation> before = map.observations;
  const auto num_involving = static_cast<int64_t>(
      std::count_if(before.begin(), before.end(), involves_occluded));
  ASSERT_GT(num_involving, 0);

  PbaOptions options;
  options.max_iterations = 1;
  options.pyramid.reassociation_threshold = 10.0;
  const PbaResult result =
      RunPba(options, PhotometricOptions(), scene.images, &map);
  EXPECT_EQ(result.num_observations_dropped,
            static_cast<int64_t>(before.size() - map.observations.size()));
  EXPECT_EQ(result.num_observations,
            static_cast<int64_t>(map.observations.size()));
  const auto num_kept_involving = static_cast<int64_t>(std::count_if(
      map.observations.begin(), map.observations.end(), involves_occluded));
  const int64_t num_others =
      static_cast<int64_t>(before.size()) - num_involving;
  const int64_t num_kept_others =
      static_cast<int64_t>(map.observations.size()) - num_kept_involving;
  EXPECT_LT(num_kept_involving, num_involving / 10)
      << num_kept_involving << " of " << num_involving;
  EXPECT_GT(num_kept_others, num_others * 95 / 100)
      << num_kept_others << " of " << num_others;
}

TEST(PbaOptions, CheckRejectsOutOfRangeValues) {
  std::string why;
  EXPECT_TRUE(PbaOptions().Check(&why));
  // The messages name the field but not yet the rejected value.
  PbaOptions options;
  options.max_iterations = 0;
  EXPECT_TRUE(CheckRejects(options, "max_iterations"));
  options = PbaOptions();
  options.lm.min_inv_dist = 0.0;
  EXPECT_TRUE(CheckRejects(options, "min_inv_dist"));
  options = PbaOptions();
  options.initial_trust_region_radius = -1.0;
  EXPECT_TRUE(CheckRejects(options, "initial_trust_region_radius"));
  options = PbaOptions();
  options.pyramid.levels = 0;
  EXPECT_TRUE(CheckRejects(options, "levels"));
  options = PbaOptions();
  options.pyramid.coarse_max_iterations = 0;
  EXPECT_TRUE(CheckRejects(options, "coarse_max_iterations"));
  options = PbaOptions();
  options.pyramid.reassociation_threshold = -1.0;
  EXPECT_TRUE(CheckRejects(options, "reassociation_threshold"));
  // No pattern pixel costs more than the outlier threshold's cap.
  TinyScene scene = MakeTinyScene(18);
  options = PbaOptions();
  options.pyramid.reassociation_threshold = 7.0;
  PhotometricOptions photometric;
  photometric.outlier_threshold = 7.0;
  EXPECT_THROW(RunPba(options, photometric, scene.images, &scene.synthetic.map),
               std::invalid_argument);
  // More levels than the 160x120 camera halves to (7 to 1 pixel rows), and
  // a billion: rejected before any level is made.
  for (int levels : {8, 1000000000}) {
    options = PbaOptions();
    options.pyramid.levels = levels;
    EXPECT_THROW(RunPba(options, PhotometricOptions(), scene.images,
                        &scene.synthetic.map),
                 std::invalid_argument);
  }
  LinearSolver solver = LinearSolver::kSparseSchur;
  EXPECT_TRUE(FromString("iterative_schur", &solver));
  EXPECT_EQ(ToString(solver), "iterative_schur");
  EXPECT_FALSE(FromString("dense_qr", &solver));
  SparseLibrary library = SparseLibrary::kEigen;
  EXPECT_TRUE(FromString("suite_sparse", &library));
  EXPECT_EQ(ToString(library), "suite_sparse");
  EXPECT_FALSE(FromString("cx_sparse", &library));
}

}  // namespace
}  // namespace dpba
