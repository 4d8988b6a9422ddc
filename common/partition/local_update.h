// One cluster's side of Algorithm 1 (paper sec. 4.2, suppl. B;
// docs/design.md "Distributed formulation"), independent of how the
// cluster talks to the master: the gauge transform of all its local
// variables (eq. 11-12, line 8), the new penalty targets and weights
// (eq. 8, lines 5 and 9), the local update (eq. 9, line 3) and its share of
// the global cost (eq. 1).
//
// The local update is plain Levenberg-Marquardt: at most max_iterations
// iterations, stopped after max_successful_iterations successful ones; a
// step that raises the cost is rejected and λ increased. Ceres' projected
// line search for bounded parameters (d_q >= min_inv_dist) would shorten
// such a step instead, so it is off (PhotometricSolveOptions::line_search).
// The first λ of a solve is min(max_initial_lambda, the smallest λ of a
// successful step in this cluster's previous solve); after a solve without
// a successful step the previous first λ stays (NextInitialLambda).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/geometry/image.h"
#include "common/partition/consensus.h"
#include "common/partition/decomposition.h"
#include "common/photometric/photometric_problem.h"
#include "common/photometric/photometric_residual.h"

namespace dpba {

// The local solver's options (defaults from suppl. B / Table 4).
struct LocalUpdateOptions {
  int max_iterations = 10;  // N_max^local: LM iterations, >= 1
  // N_max^local success (suppl. B: 2; docs/design.md "Convergence"); 0: no
  // limit.
  int max_successful_iterations = 1;
  double max_initial_lambda = 1e-4;  // λ_max^init, > 0
  LmSolverOptions lm;  // its keys in place: dpba.local.num_threads, ...
  // LM iterations of the final refit (LocalUpdate::Refit), >= 0; 0: none.
  int refit_iterations = 10;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("max_iterations", &max_iterations,
      "LM iterations per local update (N_max^local), >= 1");
    v("max_successful_iterations", &max_successful_iterations,
      "successful LM iterations that end a local update, >= 0 (0: no "
      "limit)");
    v("max_initial_lambda", &max_initial_lambda,
      "largest initial LM damping lambda of a local update, > 0");
    lm.VisitFields(v);
    v("refit_iterations", &refit_iterations,
      "LM iterations of the final refit of the points and single-copy "
      "frames to the final globals, >= 0 (0: none)");
  }
  bool Check(std::string* why) const;
};

// The first λ of the next solve after a solve that started at
// initial_lambda: min(max_initial_lambda, summary.min_successful_lambda)
// when a step succeeded, initial_lambda otherwise.
double NextInitialLambda(double max_initial_lambda, double initial_lambda,
                         const PhotometricSolveSummary& summary);

struct LocalUpdateResult {
  // The consensus frames (scope order) and their local values after the
  // step: what the master gathers (sec. 4.2, step 2).
  ClusterCopies copies;
  double initial_lambda = 0.0;  // λ of the first LM iteration (radius 1/λ)
  // The solve, in eq. (9) units: initial_/final_photometric_cost are Σ w F
  // (the cluster's first sum of eq. 7) before and after it, initial_/
  // final_penalty_cost Σ P (eq. 8); num_iterations, num_successful_
  // iterations, min_successful_lambda, the iteration records, termination
  // and IsSolutionUsable(). Invalid pixels are not counted (GlobalCostShare
  // counts them).
  PhotometricSolveSummary summary;
  double wall_seconds = 0.0;  // the whole Step
  double cpu_seconds = 0.0;   // ProcessCpuSeconds over the Step
};

// Local indices are positions in the cluster's scope (decomposition.h).
class LocalUpdate {
 public:
  // images[k] is local frame k's image, as ClusterImages gives them (not
  // owned, must outlive this). Builds the cluster's problem once. Throws
  // std::invalid_argument on failed options or inconsistent data.
  LocalUpdate(ClusterProblem cluster, std::vector<const Image*> images,
              const PhotometricOptions& photometric_options,
              const LocalUpdateOptions& options);

  // One outer iteration's work: transforms every local frame and point by
  // `gauge` (eq. 11-12), sets each penalty's Θ_i to its entry of
  // globals_of_consensus_frames (one per consensus_frames() entry, in that
  // order) and its weights to rho, and runs the local update (eq. 9) from
  // there. Throws std::invalid_argument on a size mismatch, s̃ <= 0 or
  // negative weights.
  LocalUpdateResult Step(
      const std::vector<FrameParameters>& globals_of_consensus_frames,
      const Gauge& gauge, const PenaltyWeights& rho);

  // Moves the cluster to another level of the image pyramid (docs/design.md
  // "Coarse to fine"): `camera` at that level, images[k] local frame k's
  // image there (as for the constructor) and the host patches made from
  // them (one per scope point). The state, the penalties and the next
  // first λ are kept; the problem's structure is built anew. Throws
  // std::invalid_argument on a size mismatch (the update is unusable after
  // a throw from the problem's constructor).
  void SetResolution(const Camera& camera, std::vector<const Image*> images,
                     std::vector<HostPatch> patches);

  // This cluster's share of eq. (1): the residuals of the points it owns
  // (point_is_owned; all their targets are in its scope, eq. 4) with the
  // whole problem's weight (1 in eq. 1), at the global variables: Θ_i of
  // `consensus_globals` (one per consensus frame, in scope order) for the
  // consensus frames, and the local variables after `gauge` (eq. 11-12:
  // single-copy frames, inverse distances d / s̃) for the rest. Summed over
  // clusters, eq. (1) at the global variables. The state is left alone.
  // Throws std::invalid_argument on a size mismatch.
  PhotometricCostSummary GlobalCostShare(
      const std::vector<FrameParameters>& consensus_globals,
      const Gauge& gauge) const;

  // The end of the solve (docs/design.md "Finish"): transforms the local
  // variables by `gauge` (eq. 11-12) and sets the consensus frames to
  // `consensus_globals` (one per consensus frame, in scope order), so the
  // state is in the globals' gauge. Throws std::invalid_argument on a size
  // mismatch or s̃ <= 0.
  void AdoptGlobals(const std::vector<FrameParameters>& consensus_globals,
                    const Gauge& gauge);
  // After AdoptGlobals: LM on this cluster's share of eq. (1) (the owned
  // points' residuals, whole-problem weights) over the owned points and the
  // single-copy frames, the consensus frames held at their globals; no
  // other cluster's residual reads these variables, so each cluster's refit
  // lowers eq. (1) by its own decrease. At most options.refit_iterations
  // iterations (none when 0).
  PhotometricSolveSummary Refit();

  // The frames of F^l (frame_in_partition) and their local values, in whole
  // problem indices: each frame is in exactly one F^l.
  struct OwnedFrames {
    std::vector<int64_t> frames;
    std::vector<FrameParameters> local;
  };
  OwnedFrames GetOwnedFrames() const;
  // The points this cluster owns and their local d_q^l, in whole problem
  // indices: the values of the final map.
  struct OwnedPoints {
    std::vector<int64_t> points;
    std::vector<double> inv_dist;
  };
  OwnedPoints GetOwnedPoints() const;

  // What a bit-identical continuation of the local updates needs
  // (docs/design.md "Checkpoints"): θ^l and d^l in scope order and the next
  // update's first λ. Restore throws std::invalid_argument naming the sizes
  // or the λ when `state` does not fit this cluster.
  struct SavedState {
    std::vector<FrameParameters> frames;
    std::vector<double> inv_dist;
    double initial_lambda = 0.0;
  };
  SavedState Save() const;
  void Restore(const SavedState& state);

  const ClusterScope& scope() const { return scope_; }
  // Whole-problem indices of the consensus frames (those with a penalty).
  const std::vector<int64_t>& consensus_frames() const {
    return consensus_frames_;
  }
  // The first λ of the next Step.
  double initial_lambda() const { return initial_lambda_; }
  // The cluster problem at its current state (eq. 9).
  const PhotometricProblem& problem() const { return *problem_; }

 private:
  struct State {
    std::vector<FrameParameters> frames;
    std::vector<double> inv_dist;
  };
  // The local variables after `gauge` with the consensus frames at
  // consensus_globals; throws std::invalid_argument naming `caller` on a
  // size mismatch.
  State StateAtGlobals(const std::vector<FrameParameters>& consensus_globals,
                       const Gauge& gauge, const char* caller) const;

  LocalUpdateOptions options_;
  ClusterScope scope_;
  std::vector<int64_t> consensus_frames_;
  // The owned points' observations with the whole problem's weight.
  std::vector<PhotometricObservation> owned_observations_;
  PhotometricOptions photometric_options_;
  std::unique_ptr<PhotometricProblem> problem_;
  double initial_lambda_;
};

}  // namespace dpba
