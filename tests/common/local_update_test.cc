#include "common/partition/local_update.h"

#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "common/geometry/geometry.h"
#include "common/geometry/image.h"
#include "common/partition/clustering.h"
#include "common/partition/consensus.h"
#include "common/partition/decomposition.h"
#include "common/photometric/frame_manifold.h"
#include "common/photometric/map_problem.h"
#include "common/photometric/photometric_problem.h"
#include "common/photometric/photometric_residual.h"
#include "tests/support/check_message.h"
#include "tests/support/random_gauge.h"
#include "tests/support/tiny_scene.h"

namespace dpba {
namespace {

using test_support::CheckRejects;
using test_support::RandomGauge;
using test_support::RandomVector;
using test_support::TinyScene;

constexpr int kNumClusters = 3;
// The same residuals summed in another order or by Ceres, or at variables
// moved along the gauge orbit (the projections change by rounding only).
constexpr double kCostRelTol = 1e-9;
// A trust-region radius read back from Ceres.
constexpr double kRadiusRelTol = 1e-12;
// A unit quaternion normalised once more (the problem normalises its frames).
constexpr double kNormaliseTol = 1e-15;
// Rotation noise, rad, of the frames of the cost-raising start (10x that in
// translation): Ceres' first LM step from there at λ = 1e-4 raises the
// cost of cluster 0.
constexpr double kOvershootRotation = 0.02;

void ExpectRelNear(double actual, double expected, double rel_tol) {
  EXPECT_NEAR(actual, expected, rel_tol * std::abs(expected));
}

void ExpectFrameNear(const FrameParameters& actual,
                     const FrameParameters& expected, double tol) {
  for (size_t c = 0; c < actual.size(); ++c) {
    EXPECT_NEAR(actual[c], expected[c], tol) << "coordinate " << c;
  }
}

// Every frame rotated by ~rotation_rad and moved by ~10 rotation_rad.
void PerturbFrames(double rotation_rad, unsigned seed,
                   std::vector<FrameParameters>* frames) {
  std::mt19937 rng(seed);
  for (FrameParameters& frame : *frames) {
    const SE3 pose = CamFromWorld(frame);
    const Vec3 omega = RandomVector(rotation_rad, &rng);
    const Vec3 dt = RandomVector(10.0 * rotation_rad, &rng);
    frame = ToFrameParameters(
        SE3(ExpSO3(omega) * pose.rotation, pose.translation + dt), frame[7],
        frame[8]);
  }
}

// The penalty targets of `update`'s consensus frames from globals by frame.
std::vector<FrameParameters> ConsensusGlobals(
    const LocalUpdate& update, const std::vector<FrameParameters>& globals) {
  std::vector<FrameParameters> selected;
  for (int64_t i : update.consensus_frames()) selected.push_back(globals[i]);
  return selected;
}

// Eq. (9) of `update`'s problem after Step's preparation (gauge, Θ, ρ),
// without Ceres or the problem: the reference for the solve's start.
PhotometricCost PreparedObjective(const LocalUpdate& update,
                                  const std::vector<FrameParameters>& globals,
                                  const Gauge& gauge,
                                  const PenaltyWeights& rho) {
  const PhotometricProblem& problem = update.problem();
  const PhotometricProblemData& data = problem.data();
  std::vector<FrameParameters> frames = problem.frames();
  std::vector<double> inv_dist = problem.inv_dist();
  ApplyGauge(gauge, &frames, &inv_dist);
  PhotometricCost cost;
  cost.photometric = EvaluatePhotometricCost(
                         data.camera, problem.images(), frames, data.patches,
                         inv_dist, data.observations, PhotometricOptions())
                         .cost;
  for (size_t k = 0; k < data.penalties.size(); ++k) {
    const FramePenalty penalty{data.penalties[k].frame, globals[k], rho};
    cost.penalty += FramePenaltyCost(penalty, frames[penalty.frame]);
  }
  return cost;
}

TEST(LocalUpdateOptions, DefaultsAreSupplementBsButOneStep) {
  // docs/design.md "Convergence": one successful step per outer iteration
  // instead of suppl. B's 2.
  const LocalUpdateOptions options;
  EXPECT_EQ(options.max_iterations, 10);
  EXPECT_EQ(options.max_successful_iterations, 1);
  EXPECT_EQ(options.refit_iterations, 10);
  EXPECT_EQ(options.max_initial_lambda, 1e-4);
  EXPECT_EQ(options.lm.linear_system.num_threads, 1);
  EXPECT_EQ(options.lm.linear_system.linear_solver, LinearSolver::kSparseSchur);
  EXPECT_EQ(options.lm.linear_system.sparse_library, SparseLibrary::kEigen);
  EXPECT_EQ(options.lm.min_inv_dist, 1e-6);
  std::string why;
  EXPECT_TRUE(options.Check(&why)) << why;
}

TEST(LocalUpdateOptions, CheckRejectionsNameKeyAndValue) {
  LocalUpdateOptions options;
  options.max_iterations = 0;
  EXPECT_TRUE(CheckRejects(options, "max_iterations", 0));
  options = LocalUpdateOptions();
  options.max_successful_iterations = -1;
  EXPECT_TRUE(CheckRejects(options, "max_successful_iterations", -1));
  options = LocalUpdateOptions();
  options.max_initial_lambda = 0.0;
  EXPECT_TRUE(CheckRejects(options, "max_initial_lambda", 0.0));
  options.max_initial_lambda = std::nan("");
  EXPECT_TRUE(CheckRejects(options, "max_initial_lambda", std::nan("")));
  options = LocalUpdateOptions();
  options.lm.linear_system.num_threads = 0;
  EXPECT_TRUE(CheckRejects(options, "num_threads", 0));
  options = LocalUpdateOptions();
  options.lm.min_inv_dist = -1.0;
  EXPECT_TRUE(CheckRejects(options, "min_inv_dist", -1.0));
  options = LocalUpdateOptions();
  options.refit_iterations = -1;
  EXPECT_TRUE(CheckRejects(options, "refit_iterations", -1));
}

TEST(NextInitialLambda, FollowsSupplementB) {
  PhotometricSolveSummary summary;
  // No successful step: the previous first λ stays, even below the cap.
  EXPECT_EQ(NextInitialLambda(1e-4, 3e-7, summary), 3e-7);
  EXPECT_EQ(NextInitialLambda(1e-4, 1e-4, summary), 1e-4);
  // Otherwise the smallest successful λ, capped at λ_max^init.
  summary.num_successful_iterations = 2;
  summary.min_successful_lambda = 2e-6;
  EXPECT_EQ(NextInitialLambda(1e-4, 3e-7, summary), 2e-6);
  summary.min_successful_lambda = 5e-3;
  EXPECT_EQ(NextInitialLambda(1e-4, 3e-7, summary), 1e-4);
}

class LocalUpdateTinyScene : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new TinyScene(test_support::MakeTinyScene(3));
    central_ = new PhotometricProblemData(
        MakeCentralProblemData(scene_->synthetic.map, scene_->images));
    ClusteringOptions clustering;
    clustering.num_clusters = kNumClusters;
    decomposition_ = new Decomposition(Decompose(
        *central_,
        ClusterFrames(scene_->synthetic.map, clustering, 1).cluster_of_frame,
        kNumClusters));
  }
  static void TearDownTestSuite() {
    delete decomposition_;
    delete central_;
    delete scene_;
  }

  static ClusterProblem Cluster(int l) {
    return MakeClusterProblem(*central_, *decomposition_, l);
  }
  // Cluster l with its frames moved to the cost-raising start.
  static ClusterProblem OvershootingCluster(int l) {
    ClusterProblem cluster = Cluster(l);
    PerturbFrames(kOvershootRotation, l, &cluster.data.frames);
    return cluster;
  }
  static std::unique_ptr<LocalUpdate> MakeUpdate(
      ClusterProblem cluster, const LocalUpdateOptions& options = {}) {
    std::vector<const Image*> images =
        ClusterImages(cluster.scope, scene_->images);
    return std::make_unique<LocalUpdate>(std::move(cluster), std::move(images),
                                         PhotometricOptions(), options);
  }
  static PenaltyWeights Rho(int outer_iteration) {
    return ConsensusPenaltyWeights(
        ConsensusOptions(), ConsensusKappa(*decomposition_), outer_iteration);
  }

  static TinyScene* scene_;
  static PhotometricProblemData* central_;
  static Decomposition* decomposition_;
};

TinyScene* LocalUpdateTinyScene::scene_ = nullptr;
PhotometricProblemData* LocalUpdateTinyScene::central_ = nullptr;
Decomposition* LocalUpdateTinyScene::decomposition_ = nullptr;

TEST_F(LocalUpdateTinyScene, StepNeverRaisesTheClusterObjective) {
  std::vector<std::unique_ptr<LocalUpdate>> updates;
  for (int l = 0; l < kNumClusters; ++l) {
    updates.push_back(MakeUpdate(Cluster(l)));
  }
  // Two outer iterations of Algorithm 1 from the map's state: the first
  // with Θ = the map and identity gauges, the second after the consensus.
  std::vector<FrameParameters> globals = central_->frames;
  std::vector<Gauge> gauges(kNumClusters, Gauge::Identity());
  double step_seconds = 0.0;
  for (int k = 0; k < 2; ++k) {
    std::vector<ClusterCopies> copies;
    for (int l = 0; l < kNumClusters; ++l) {
      SCOPED_TRACE("outer iteration " + std::to_string(k) + ", cluster " +
                   std::to_string(l));
      LocalUpdate& update = *updates[l];
      const std::vector<FrameParameters> targets =
          ConsensusGlobals(update, globals);
      const PhotometricCost before =
          PreparedObjective(update, targets, gauges[l], Rho(k));
      const LocalUpdateResult result = update.Step(targets, gauges[l], Rho(k));
      step_seconds += result.wall_seconds;
      const PhotometricSolveSummary& summary = result.summary;
      ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
      ExpectRelNear(summary.initial_photometric_cost, before.photometric,
                    kCostRelTol);
      ExpectRelNear(summary.initial_penalty_cost, before.penalty, kCostRelTol);
      EXPECT_GE(summary.num_successful_iterations, 1);
      const PhotometricCost after = update.problem().EvaluateCost();
      ExpectRelNear(summary.final_photometric_cost, after.photometric,
                    kCostRelTol);
      ExpectRelNear(summary.final_penalty_cost, after.penalty, kCostRelTol);
      EXPECT_LT(after.Total(), before.Total() * (1.0 + kCostRelTol));
      EXPECT_LT(
          summary.final_photometric_cost + summary.final_penalty_cost,
          summary.initial_photometric_cost + summary.initial_penalty_cost);
      // The gathered copies are the consensus frames' new local values.
      EXPECT_EQ(result.copies.frames, update.consensus_frames());
      ASSERT_EQ(result.copies.local.size(), update.consensus_frames().size());
      for (size_t c = 0; c < result.copies.local.size(); ++c) {
        EXPECT_EQ(
            result.copies.local[c],
            update.problem().frames()[update.problem().penalties()[c].frame]);
      }
      EXPECT_GT(result.wall_seconds, 0.0);
      EXPECT_GT(result.cpu_seconds, 0.0);
      copies.push_back(result.copies);
    }
    const ConsensusResult consensus = RunConsensus(
        ConsensusOptions(), copies, static_cast<int64_t>(globals.size()));
    for (size_t i = 0; i < globals.size(); ++i) {
      if (decomposition_->copies_of_frame[i] >= 2) {
        globals[i] = consensus.globals[i];
      }
    }
    gauges = consensus.gauges;
  }
  RecordProperty("mean_step_wall_seconds",
                 std::to_string(step_seconds / (2 * kNumClusters)));
}

// Issue 12 on penalised cluster problems (weights 1/n_iqj, consensus
// penalties): three local updates of every cluster on the native solver and
// on Ceres, each from the state the last one left, take the same steps and
// reach the same costs.
TEST_F(LocalUpdateTinyScene, NativeAndCeresLocalUpdatesAgree) {
  constexpr double kSolverCostRelTol = 1e-6;
  for (int l = 0; l < kNumClusters; ++l) {
    SCOPED_TRACE("cluster " + std::to_string(l));
    LocalUpdateOptions ceres_options;
    ceres_options.lm.solver = PhotometricSolver::kCeres;
    const auto native = MakeUpdate(Cluster(l));
    const auto ceres = MakeUpdate(Cluster(l), ceres_options);
    ASSERT_EQ(native->problem().solver(), PhotometricSolver::kNative);
    const std::vector<FrameParameters> targets =
        ConsensusGlobals(*native, central_->frames);
    for (int k = 0; k < 3; ++k) {
      const LocalUpdateResult a =
          native->Step(targets, Gauge::Identity(), Rho(k));
      const LocalUpdateResult e =
          ceres->Step(targets, Gauge::Identity(), Rho(k));
      ASSERT_TRUE(a.summary.IsSolutionUsable()) << a.summary.message;
      ASSERT_TRUE(e.summary.IsSolutionUsable()) << e.summary.message;
      ExpectRelNear(a.initial_lambda, e.initial_lambda, kSolverCostRelTol);
      EXPECT_EQ(a.summary.num_successful_iterations,
                e.summary.num_successful_iterations)
          << "update " << k;
      ExpectRelNear(
          a.summary.final_photometric_cost + a.summary.final_penalty_cost,
          e.summary.final_photometric_cost + e.summary.final_penalty_cost,
          kSolverCostRelTol);
    }
  }
}

TEST_F(LocalUpdateTinyScene, InitialLambdaFollowsThePreviousSolve) {
  // Suppl. B's two successful steps per solve.
  LocalUpdateOptions two_steps;
  two_steps.max_successful_iterations = 2;
  // From the map's state: the first step at λ_max^init, the next at the
  // smallest successful λ of the first, which is below it.
  {
    const auto update = MakeUpdate(Cluster(1), two_steps);
    const std::vector<FrameParameters> targets =
        ConsensusGlobals(*update, central_->frames);
    const LocalUpdateResult first =
        update->Step(targets, Gauge::Identity(), Rho(0));
    EXPECT_EQ(first.initial_lambda, 1e-4);
    ExpectRelNear(first.summary.iterations.at(0).trust_region_radius, 1e4,
                  kRadiusRelTol);
    ASSERT_EQ(first.summary.num_successful_iterations, 2);
    ASSERT_LT(first.summary.min_successful_lambda, 1e-4);
    EXPECT_EQ(update->initial_lambda(), first.summary.min_successful_lambda);
    const LocalUpdateResult second =
        update->Step(targets, Gauge::Identity(), Rho(1));
    EXPECT_EQ(second.initial_lambda, first.summary.min_successful_lambda);
    ExpectRelNear(second.summary.iterations.at(0).trust_region_radius,
                  1.0 / second.initial_lambda, kRadiusRelTol);
  }
  // From the cost-raising start, rejected steps raise λ above λ_max^init
  // before two succeed: the next step is capped at λ_max^init.
  {
    const auto update = MakeUpdate(OvershootingCluster(0), two_steps);
    const std::vector<FrameParameters> targets =
        MakeClusterCopies(update->scope(), update->problem().frames()).local;
    const LocalUpdateResult result =
        update->Step(targets, Gauge::Identity(), Rho(0));
    ASSERT_EQ(result.summary.num_successful_iterations, 2);
    ASSERT_GT(result.summary.min_successful_lambda, 1e-4);
    EXPECT_EQ(update->initial_lambda(), 1e-4);
  }
  // Without a successful step the first λ stays.
  {
    LocalUpdateOptions options;
    options.max_iterations = 2;
    const auto update = MakeUpdate(OvershootingCluster(0), options);
    const std::vector<FrameParameters> targets =
        MakeClusterCopies(update->scope(), update->problem().frames()).local;
    const LocalUpdateResult result =
        update->Step(targets, Gauge::Identity(), Rho(0));
    EXPECT_EQ(result.initial_lambda, 1e-4);
    ASSERT_EQ(result.summary.num_successful_iterations, 0);
    EXPECT_EQ(update->initial_lambda(), 1e-4);
  }
}

TEST_F(LocalUpdateTinyScene, PlainLmRejectsAStepThatRaisesTheCost) {
  ClusterProblem cluster = OvershootingCluster(0);
  const auto update = MakeUpdate(cluster);
  const std::vector<FrameParameters> targets =
      MakeClusterCopies(update->scope(), update->problem().frames()).local;
  const LocalUpdateResult result =
      update->Step(targets, Gauge::Identity(), Rho(0));
  const std::vector<PhotometricIterationRecord>& records =
      result.summary.iterations;
  ASSERT_GE(records.size(), 2u);
  // The first step raises the cost, and plain LM rejects it.
  EXPECT_GT(records[1].candidate_cost, records[0].cost);
  EXPECT_FALSE(records[1].successful);
  for (size_t n = 1; n < records.size(); ++n) {
    SCOPED_TRACE("iteration " + std::to_string(n));
    if (records[n].successful) {
      EXPECT_LT(records[n].cost, records[n - 1].cost);
    } else {
      EXPECT_EQ(records[n].cost, records[n - 1].cost);
      EXPECT_LT(records[n].trust_region_radius,
                records[n - 1].trust_region_radius);
    }
  }
  for (double d : update->problem().inv_dist()) ASSERT_GE(d, 1e-6);

  // Ceres' projected line search, on by default, accepts the same first
  // step shortened instead.
  PhotometricProblem problem(
      cluster.data, ClusterImages(cluster.scope, scene_->images),
      PhotometricOptions(), 1e-6, PhotometricSolver::kCeres);
  PhotometricSolveOptions options;
  options.max_iterations = 1;
  options.initial_trust_region_radius = 1e4;
  ASSERT_TRUE(options.line_search);
  const PhotometricSolveSummary searched = problem.Solve(options);
  ASSERT_EQ(searched.iterations.size(), 2u);
  EXPECT_TRUE(searched.iterations[1].successful);
  EXPECT_LT(searched.iterations[1].step_norm, records[1].step_norm);
}

TEST_F(LocalUpdateTinyScene, GaugeTransformKeepsThePhotometricCost) {
  std::mt19937 rng(7);
  LocalUpdateOptions options;
  options.max_iterations = 1;
  for (int l = 0; l < kNumClusters; ++l) {
    SCOPED_TRACE("cluster " + std::to_string(l));
    const auto update = MakeUpdate(Cluster(l), options);
    const Gauge gauge = RandomGauge(&rng);
    const std::vector<FrameParameters> targets =
        ConsensusGlobals(*update, central_->frames);
    const double untransformed = update->problem().EvaluateCost().photometric;
    const PhotometricCost prepared =
        PreparedObjective(*update, targets, gauge, Rho(0));
    ExpectRelNear(prepared.photometric, untransformed, kCostRelTol);
    const LocalUpdateResult result = update->Step(targets, gauge, Rho(0));
    // The solve started from the transformed frames and points.
    ExpectRelNear(result.summary.initial_photometric_cost, untransformed,
                  kCostRelTol);
    ExpectRelNear(result.summary.initial_penalty_cost, prepared.penalty,
                  kCostRelTol);
    EXPECT_GT(prepared.penalty, 0.0);
  }
}

TEST_F(LocalUpdateTinyScene, GlobalCostSharesSumToTheCentralCost) {
  std::vector<const Image*> all_images;
  for (const Image& image : scene_->images) all_images.push_back(&image);
  const PhotometricProblem central(*central_, all_images, PhotometricOptions(),
                                   1e-6);
  const PhotometricCost central_cost = central.EvaluateCost();
  ASSERT_GT(central_cost.photometric, 0.0);
  // At the identity gauge, and at a gauge applied to the globals too (the
  // whole map moved by ξ: every residual is unchanged, eq. 11-12).
  std::mt19937 rng(11);
  for (const Gauge& gauge : {Gauge::Identity(), RandomGauge(&rng)}) {
    SCOPED_TRACE("gauge scale " + std::to_string(gauge.s_tilde));
    double sum = 0.0;
    int64_t num_valid = 0;
    for (int l = 0; l < kNumClusters; ++l) {
      const auto update = MakeUpdate(Cluster(l));
      std::vector<FrameParameters> globals;
      for (const FrameParameters& global :
           ConsensusGlobals(*update, central_->frames)) {
        globals.push_back(ApplyGauge(gauge, global));
      }
      const std::vector<FrameParameters> state = update->problem().frames();
      const std::vector<double> inv_dist = update->problem().inv_dist();
      const PhotometricCostSummary share =
          update->GlobalCostShare(globals, gauge);
      EXPECT_EQ(update->problem().frames(), state);
      EXPECT_EQ(update->problem().inv_dist(), inv_dist);
      sum += share.cost;
      num_valid += share.num_valid;
    }
    ExpectRelNear(sum, central_cost.photometric, kCostRelTol);
    EXPECT_EQ(num_valid, central_cost.num_valid);
  }
}

TEST_F(LocalUpdateTinyScene, AdoptGlobalsPutsTheStateInTheGlobalsGauge) {
  std::mt19937 rng(5);
  const Gauge gauge = RandomGauge(&rng);
  for (int l = 0; l < kNumClusters; ++l) {
    SCOPED_TRACE("cluster " + std::to_string(l));
    const auto update = MakeUpdate(OvershootingCluster(l));
    const std::vector<FrameParameters> globals =
        ConsensusGlobals(*update, central_->frames);
    const double before = update->GlobalCostShare(globals, gauge).cost;
    update->AdoptGlobals(globals, gauge);
    ExpectRelNear(update->GlobalCostShare(globals, Gauge::Identity()).cost,
                  before, kCostRelTol);
    size_t next = 0;
    for (size_t k = 0; k < update->scope().frames.size(); ++k) {
      if (!update->scope().frame_is_shared[k]) continue;
      ExpectFrameNear(update->problem().frames()[k], globals[next++],
                      kNormaliseTol);
    }
  }
}

TEST_F(LocalUpdateTinyScene, RefitLowersTheCostShareWithTheConsensusFixed) {
  LocalUpdateOptions no_refit;
  no_refit.refit_iterations = 0;
  for (int l = 0; l < kNumClusters; ++l) {
    SCOPED_TRACE("cluster " + std::to_string(l));
    // The single-copy frames off, the consensus frames at the truth.
    const auto update = MakeUpdate(OvershootingCluster(l));
    const std::vector<FrameParameters> globals =
        ConsensusGlobals(*update, central_->frames);
    update->AdoptGlobals(globals, Gauge::Identity());
    const std::vector<FrameParameters> frames = update->problem().frames();
    const std::vector<double> inv_dist = update->problem().inv_dist();
    const double before =
        update->GlobalCostShare(globals, Gauge::Identity()).cost;
    const PhotometricSolveSummary summary = update->Refit();
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.message;
    EXPECT_GT(summary.num_successful_iterations, 0);
    EXPECT_LE(summary.num_iterations, LocalUpdateOptions().refit_iterations);
    const double after =
        update->GlobalCostShare(globals, Gauge::Identity()).cost;
    EXPECT_LT(after, 0.99 * before);
    ExpectRelNear(summary.final_photometric_cost, after, 1e-6);
    const ClusterScope& scope = update->scope();
    for (size_t k = 0; k < scope.frames.size(); ++k) {
      if (scope.frame_is_shared[k]) {
        EXPECT_EQ(update->problem().frames()[k], frames[k]) << "frame " << k;
      }
    }
    for (size_t q = 0; q < scope.points.size(); ++q) {
      if (!scope.point_is_owned[q]) {
        EXPECT_EQ(update->problem().inv_dist()[q], inv_dist[q])
            << "point " << q;
      }
    }
    // refit_iterations 0: nothing moves.
    const auto kept = MakeUpdate(OvershootingCluster(l), no_refit);
    kept->AdoptGlobals(globals, Gauge::Identity());
    const std::vector<FrameParameters> kept_frames = kept->problem().frames();
    EXPECT_EQ(kept->Refit().num_iterations, 0);
    EXPECT_EQ(kept->problem().frames(), kept_frames);
  }
}

TEST_F(LocalUpdateTinyScene, OwnedVariablesCoverTheMapOnce) {
  std::vector<int> frame_owners(central_->frames.size(), 0);
  std::vector<int> point_owners(central_->inv_dist.size(), 0);
  for (int l = 0; l < kNumClusters; ++l) {
    const auto update = MakeUpdate(Cluster(l));
    const LocalUpdate::OwnedFrames frames = update->GetOwnedFrames();
    ASSERT_EQ(frames.frames.size(), frames.local.size());
    for (size_t k = 0; k < frames.frames.size(); ++k) {
      ++frame_owners[frames.frames[k]];
      ExpectFrameNear(frames.local[k], central_->frames[frames.frames[k]],
                      kNormaliseTol);
    }
    const LocalUpdate::OwnedPoints points = update->GetOwnedPoints();
    ASSERT_EQ(points.points.size(), points.inv_dist.size());
    for (size_t k = 0; k < points.points.size(); ++k) {
      ++point_owners[points.points[k]];
      EXPECT_EQ(points.inv_dist[k], central_->inv_dist[points.points[k]]);
    }
    std::vector<int64_t> shared;
    for (size_t k = 0; k < update->scope().frames.size(); ++k) {
      if (update->scope().frame_is_shared[k]) {
        shared.push_back(update->scope().frames[k]);
      }
    }
    EXPECT_EQ(update->consensus_frames(), shared);
  }
  for (int count : frame_owners) EXPECT_EQ(count, 1);
  std::vector<bool> observed(central_->inv_dist.size(), false);
  for (const PhotometricObservation& obs : central_->observations) {
    observed[obs.point] = true;
  }
  for (size_t q = 0; q < point_owners.size(); ++q) {
    EXPECT_EQ(point_owners[q], observed[q] ? 1 : 0) << "point " << q;
  }
}

// Moving to pyramid level 1 (docs/design.md "Coarse to fine") keeps the
// state and the next first λ, and from there the update is the one built at
// level 1 from that state: the same costs and the same step.
TEST_F(LocalUpdateTinyScene, SetResolutionIsAnUpdateBuiltAtThatLevel) {
  const auto moved = MakeUpdate(OvershootingCluster(0));
  const std::vector<FrameParameters> globals =
      ConsensusGlobals(*moved, central_->frames);
  moved->Step(globals, Gauge::Identity(), Rho(0));
  const std::vector<FrameParameters> frames = moved->problem().frames();
  const std::vector<double> inv_dist = moved->problem().inv_dist();
  const double initial_lambda = moved->initial_lambda();

  ClusterProblem coarse = Cluster(0);
  std::vector<Image> half_images(coarse.scope.frames.size());
  const std::vector<const Image*> full =
      ClusterImages(coarse.scope, scene_->images);
  for (size_t k = 0; k < full.size(); ++k) {
    if (full[k] != nullptr) half_images[k] = full[k]->HalfResolution();
  }
  const std::vector<const Image*> half = ImagePointers(half_images);
  const Camera camera = coarse.data.camera.AtLevel(1);
  std::vector<Eigen::Vector2d> host_pixels = coarse.data.host_pixels;
  for (Eigen::Vector2d& uv : host_pixels) uv = Camera::PixelAtLevel(uv, 1);
  const std::vector<HostPatch> patches =
      MakeHostPatches(camera, half, coarse.data.point_hosts, host_pixels);
  EXPECT_THROW(moved->SetResolution(camera, half, {}), std::invalid_argument);
  moved->SetResolution(camera, half, patches);
  EXPECT_EQ(moved->problem().frames(), frames);
  EXPECT_EQ(moved->problem().inv_dist(), inv_dist);
  EXPECT_EQ(moved->initial_lambda(), initial_lambda);
  EXPECT_EQ(moved->problem().data().camera.width(), camera.width());

  coarse.data.camera = camera;
  coarse.data.patches = patches;
  coarse.data.frames = frames;
  coarse.data.inv_dist = inv_dist;
  LocalUpdateOptions options;
  options.max_initial_lambda = initial_lambda;
  const auto built = std::make_unique<LocalUpdate>(
      std::move(coarse), half, PhotometricOptions(), options);
  const double moved_share =
      moved->GlobalCostShare(globals, Gauge::Identity()).cost;
  ASSERT_GT(moved_share, 0.0);
  ExpectRelNear(moved_share,
                built->GlobalCostShare(globals, Gauge::Identity()).cost,
                kCostRelTol);
  const LocalUpdateResult moved_step =
      moved->Step(globals, Gauge::Identity(), Rho(1));
  const LocalUpdateResult built_step =
      built->Step(globals, Gauge::Identity(), Rho(1));
  EXPECT_GT(moved_step.summary.num_successful_iterations, 0);
  ExpectRelNear(moved_step.summary.final_photometric_cost,
                built_step.summary.final_photometric_cost, kCostRelTol);
}

TEST_F(LocalUpdateTinyScene, RejectsInconsistentInput) {
  LocalUpdateOptions bad;
  bad.max_iterations = 0;
  EXPECT_THROW(MakeUpdate(Cluster(0), bad), std::invalid_argument);
  ClusterProblem no_penalty = Cluster(0);
  ASSERT_FALSE(no_penalty.data.penalties.empty());
  no_penalty.data.penalties.pop_back();
  EXPECT_THROW(MakeUpdate(std::move(no_penalty)), std::invalid_argument);

  const auto update = MakeUpdate(Cluster(0));
  std::vector<FrameParameters> targets =
      ConsensusGlobals(*update, central_->frames);
  targets.pop_back();
  EXPECT_THROW(update->Step(targets, Gauge::Identity(), Rho(0)),
               std::invalid_argument);
  EXPECT_THROW(update->GlobalCostShare({}, Gauge::Identity()),
               std::invalid_argument);
  EXPECT_THROW(update->AdoptGlobals(targets, Gauge::Identity()),
               std::invalid_argument);
}

}  // namespace
}  // namespace dpba
