#include "common/partition/local_update.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <utility>

#include "common/util/options.h"
#include "common/util/timer.h"

namespace dpba {
namespace {

[[noreturn]] void Invalid(const std::string& what) {
  throw std::invalid_argument("LocalUpdate: " + what);
}

const LocalUpdateOptions& Checked(const LocalUpdateOptions& options) {
  std::string why;
  if (!options.Check(&why)) Invalid("LocalUpdateOptions: " + why);
  return options;
}

// The whole-problem indices of the penalised frames, which must be exactly
// the scope's shared frames (MakeClusterProblem), once the scope is checked
// against the data.
std::vector<int64_t> ConsensusFrames(const ClusterScope& scope,
                                     const PhotometricProblemData& data) {
  CheckClusterProblem(scope, data);
  std::vector<bool> has_penalty(scope.frames.size(), false);
  std::vector<int64_t> frames;
  for (const FramePenalty& penalty : data.penalties) {
    if (penalty.frame < 0 ||
        penalty.frame >= static_cast<int64_t>(scope.frames.size()) ||
        (!frames.empty() && scope.frames[penalty.frame] <= frames.back())) {
      Invalid("penalties out of range or not in scope order");
    }
    has_penalty[penalty.frame] = true;
    frames.push_back(scope.frames[penalty.frame]);
  }
  if (has_penalty != scope.frame_is_shared) {
    Invalid("the penalties are not exactly the shared frames");
  }
  return frames;
}

// The observations of the owned points, weighted back from w/n_iqj to the
// whole problem's w (the data checked by ConsensusFrames).
std::vector<PhotometricObservation> OwnedObservations(
    const ClusterScope& scope, const PhotometricProblemData& data) {
  std::vector<PhotometricObservation> owned;
  for (size_t k = 0; k < data.observations.size(); ++k) {
    PhotometricObservation obs = data.observations[k];
    if (!scope.point_is_owned[obs.point]) continue;
    obs.weight /= scope.weights[k];
    owned.push_back(obs);
  }
  return owned;
}

}  // namespace

bool LocalUpdateOptions::Check(std::string* why) const {
  return CheckField(max_iterations >= 1, "max_iterations", ">= 1",
                    max_iterations, why) &&
         CheckField(max_successful_iterations >= 0, "max_successful_iterations",
                    ">= 0", max_successful_iterations, why) &&
         CheckField(
             std::isfinite(max_initial_lambda) && max_initial_lambda > 0.0,
             "max_initial_lambda", "> 0 and finite", max_initial_lambda, why) &&
         lm.Check(why) &&
         CheckField(refit_iterations >= 0, "refit_iterations", ">= 0",
                    refit_iterations, why);
}

double NextInitialLambda(double max_initial_lambda, double initial_lambda,
                         const PhotometricSolveSummary& summary) {
  if (summary.num_successful_iterations == 0) return initial_lambda;
  return std::min(max_initial_lambda, summary.min_successful_lambda);
}

LocalUpdate::LocalUpdate(ClusterProblem cluster,
                         std::vector<const Image*> images,
                         const PhotometricOptions& photometric_options,
                         const LocalUpdateOptions& options)
    : options_(Checked(options)),
      scope_(std::move(cluster.scope)),
      consensus_frames_(ConsensusFrames(scope_, cluster.data)),
      owned_observations_(OwnedObservations(scope_, cluster.data)),
      photometric_options_(photometric_options),
      problem_(std::make_unique<PhotometricProblem>(
          std::move(cluster.data), std::move(images), photometric_options,
          options.lm.min_inv_dist, options.lm.solver)),
      initial_lambda_(options.max_initial_lambda) {}

LocalUpdateResult LocalUpdate::Step(
    const std::vector<FrameParameters>& globals_of_consensus_frames,
    const Gauge& gauge, const PenaltyWeights& rho) {
  const auto wall_start = std::chrono::steady_clock::now();
  const double cpu_start = ProcessCpuSeconds();
  if (globals_of_consensus_frames.size() != consensus_frames_.size()) {
    Invalid("Step: need one global per consensus frame");
  }
  // Line 8 of Algorithm 1: eq. (11)-(12) on every frame and point.
  std::vector<FrameParameters> frames = problem_->frames();
  std::vector<double> inv_dist = problem_->inv_dist();
  ApplyGauge(gauge, &frames, &inv_dist);
  // Lines 5 and 9: the new Θ_i and ρ of eq. (8).
  for (size_t k = 0; k < consensus_frames_.size(); ++k) {
    problem_->SetPenalty(k, globals_of_consensus_frames[k], rho);
  }
  problem_->SetState(frames, inv_dist);

  // Line 3: plain LM on eq. (9).
  PhotometricSolveOptions solve_options;
  solve_options.max_iterations = options_.max_iterations;
  solve_options.max_successful_iterations = options_.max_successful_iterations;
  solve_options.initial_trust_region_radius = 1.0 / initial_lambda_;
  solve_options.linear_system = options_.lm.linear_system;
  solve_options.count_invalid_pixels = false;
  solve_options.line_search = false;
  solve_options.function_tolerance = 0.0;
  solve_options.parameter_tolerance = 0.0;
  LocalUpdateResult result;
  result.initial_lambda = initial_lambda_;
  result.summary = problem_->Solve(solve_options);
  initial_lambda_ = NextInitialLambda(options_.max_initial_lambda,
                                      initial_lambda_, result.summary);
  result.copies = MakeClusterCopies(scope_, problem_->frames());
  result.wall_seconds = SecondsSince(wall_start);
  result.cpu_seconds = ProcessCpuSeconds() - cpu_start;
  return result;
}

void LocalUpdate::SetResolution(const Camera& camera,
                                std::vector<const Image*> images,
                                std::vector<HostPatch> patches) {
  if (patches.size() != scope_.points.size()) {
    Invalid("SetResolution: " + std::to_string(patches.size()) +
            " host patches for " + std::to_string(scope_.points.size()) +
            " points");
  }
  PhotometricProblemData data = std::move(*problem_).ReleaseData();
  problem_.reset();
  data.camera = camera;
  data.patches = std::move(patches);
  problem_ = std::make_unique<PhotometricProblem>(
      std::move(data), std::move(images), photometric_options_,
      options_.lm.min_inv_dist, options_.lm.solver);
}

LocalUpdate::State LocalUpdate::StateAtGlobals(
    const std::vector<FrameParameters>& consensus_globals, const Gauge& gauge,
    const char* caller) const {
  if (consensus_globals.size() != consensus_frames_.size()) {
    Invalid(std::string(caller) + ": " +
            std::to_string(consensus_globals.size()) + " globals for " +
            std::to_string(consensus_frames_.size()) + " consensus frames");
  }
  State state{problem_->frames(), problem_->inv_dist()};
  ApplyGauge(gauge, &state.frames, &state.inv_dist);
  size_t next = 0;
  for (size_t k = 0; k < state.frames.size(); ++k) {
    if (scope_.frame_is_shared[k]) state.frames[k] = consensus_globals[next++];
  }
  return state;
}

PhotometricCostSummary LocalUpdate::GlobalCostShare(
    const std::vector<FrameParameters>& consensus_globals,
    const Gauge& gauge) const {
  const State state =
      StateAtGlobals(consensus_globals, gauge, "GlobalCostShare");
  const PhotometricProblemData& data = problem_->data();
  return EvaluatePhotometricCost(data.camera, problem_->images(), state.frames,
                                 data.patches, state.inv_dist,
                                 owned_observations_, photometric_options_,
                                 options_.lm.linear_system.num_threads);
}

void LocalUpdate::AdoptGlobals(
    const std::vector<FrameParameters>& consensus_globals, const Gauge& gauge) {
  const State state = StateAtGlobals(consensus_globals, gauge, "AdoptGlobals");
  problem_->SetState(state.frames, state.inv_dist);
}

PhotometricSolveSummary LocalUpdate::Refit() {
  PhotometricSolveSummary summary;
  if (options_.refit_iterations == 0 || owned_observations_.empty()) {
    return summary;
  }
  // The owned points, renumbered, with their residuals; the consensus
  // frames and the frames no owned residual reads held fixed.
  const PhotometricProblemData& data = problem_->data();
  PhotometricProblemData refit;
  refit.camera = data.camera;
  refit.frames = data.frames;
  std::vector<int64_t> refit_point(scope_.points.size(), -1);
  for (size_t q = 0; q < scope_.points.size(); ++q) {
    if (!scope_.point_is_owned[q]) continue;
    refit_point[q] = static_cast<int64_t>(refit.inv_dist.size());
    refit.point_hosts.push_back(data.point_hosts[q]);
    refit.patches.push_back(data.patches[q]);
    refit.inv_dist.push_back(data.inv_dist[q]);
  }
  std::vector<bool> frame_is_read(scope_.frames.size(), false);
  refit.observations = owned_observations_;
  for (PhotometricObservation& obs : refit.observations) {
    frame_is_read[obs.host] = frame_is_read[obs.target] = true;
    obs.point = refit_point[obs.point];
  }
  for (size_t k = 0; k < scope_.frames.size(); ++k) {
    if (scope_.frame_is_shared[k] || !frame_is_read[k]) {
      refit.constant_frames.push_back(static_cast<int64_t>(k));
    }
  }
  PhotometricProblem problem(std::move(refit), problem_->images(),
                             photometric_options_, options_.lm.min_inv_dist,
                             options_.lm.solver);
  PhotometricSolveOptions solve_options;
  solve_options.max_iterations = options_.refit_iterations;
  solve_options.linear_system = options_.lm.linear_system;
  solve_options.count_invalid_pixels = false;
  summary = problem.Solve(solve_options);
  if (!summary.IsSolutionUsable()) {
    throw std::runtime_error("refit failed: " + summary.message);
  }
  std::vector<double> inv_dist = data.inv_dist;
  for (size_t q = 0; q < scope_.points.size(); ++q) {
    if (refit_point[q] >= 0) inv_dist[q] = problem.inv_dist()[refit_point[q]];
  }
  problem_->SetState(problem.frames(), inv_dist);
  return summary;
}

LocalUpdate::OwnedFrames LocalUpdate::GetOwnedFrames() const {
  OwnedFrames owned;
  for (size_t k = 0; k < scope_.frames.size(); ++k) {
    if (!scope_.frame_in_partition[k]) continue;
    owned.frames.push_back(scope_.frames[k]);
    owned.local.push_back(problem_->frames()[k]);
  }
  return owned;
}

LocalUpdate::SavedState LocalUpdate::Save() const {
  return {problem_->frames(), problem_->inv_dist(), initial_lambda_};
}

void LocalUpdate::Restore(const SavedState& state) {
  const std::string where = "cluster " + std::to_string(scope_.cluster);
  if (state.frames.size() != scope_.frames.size() ||
      state.inv_dist.size() != scope_.points.size()) {
    throw std::invalid_argument(
        where + ": a saved state of " + std::to_string(state.frames.size()) +
        " frames and " + std::to_string(state.inv_dist.size()) +
        " points for a scope of " + std::to_string(scope_.frames.size()) +
        " and " + std::to_string(scope_.points.size()));
  }
  if (!(std::isfinite(state.initial_lambda) && state.initial_lambda > 0.0)) {
    throw std::invalid_argument(where + ": saved initial lambda " +
                                std::to_string(state.initial_lambda));
  }
  problem_->RestoreState(state.frames, state.inv_dist);
  initial_lambda_ = state.initial_lambda;
}

LocalUpdate::OwnedPoints LocalUpdate::GetOwnedPoints() const {
  OwnedPoints owned;
  for (size_t k = 0; k < scope_.points.size(); ++k) {
    if (!scope_.point_is_owned[k]) continue;
    owned.points.push_back(scope_.points[k]);
    owned.inv_dist.push_back(problem_->inv_dist()[k]);
  }
  return owned;
}

}  // namespace dpba
