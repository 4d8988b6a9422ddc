// The photometric problem over a subset of a map: the weighted photometric
// terms and the consensus penalties of a cluster's local update (eq. 9), or
// the whole map with weight 1 and no penalties (the central pba, eq. 1),
// solved by the native LM solver or by Ceres (PhotometricSolver).
//
// Cost units. Ceres minimises ½ Σ f². The photometric blocks give
// Σ_k f_k² = w F_{i,q,j} (photometric_residual.h). A penalty block of frame
// i returns the 14 residuals
//   f = ( sqrt(ρ_R/2) vec(R_i^l − R_i), sqrt(ρ_t/2) (t_i^l − t_i),
//         sqrt(ρ_a/2) (a_i^l − a_i),    sqrt(ρ_b/2) (b_i^l − b_i) ),
// with Σ f² = P_i^l of eq. (8), rotations as matrices under the Frobenius
// norm. So Ceres' cost is exactly ½ (Σ w F + Σ P), half the cluster's term
// of eq. (7) / the objective of eq. (9), and every cost reported here is
// 2 × Ceres' cost (eq. 1 for the central problem).
//
// The problem is built once and solved many times: the penalty blocks read
// their global target Θ_i and weights ρ from storage the problem owns
// (SetPenalty), and SetState rewrites the local variables in place (the
// gauge transform between solves).
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <ceres/problem.h>
#include <ceres/types.h>

#include "common/geometry/camera.h"
#include "common/geometry/image.h"
#include "common/photometric/frame_manifold.h"
#include "common/photometric/photometric_residual.h"

namespace dpba {

// The solver behind PhotometricProblem::Solve. kNative: NativeSolver
// (native_solver.h), LM built for this problem's shape; kCeres: Ceres' LM
// with the options below, the reference.
enum class PhotometricSolver { kNative, kCeres };
// "native" | "ceres"; FromString is false on unknown.
std::string ToString(PhotometricSolver solver);
bool FromString(const std::string& name, PhotometricSolver* solver);

// Ceres' linear solver (PhotometricSolver::kCeres).
enum class LinearSolver { kSparseSchur, kIterativeSchur };
// "sparse_schur" | "iterative_schur"; FromString is false on unknown.
std::string ToString(LinearSolver solver);
bool FromString(const std::string& name, LinearSolver* solver);

// The library that factors the reduced camera system: the native solver's
// (ReducedCameraFactorization, native_solver.h) and Ceres' sparse_schur
// one. On the Ceres path, with kEigen Ceres eliminates the points in the
// order they were added (grouped by host frame), so evaluation and
// elimination walk the images and frames in order. With kSuiteSparse
// (CHOLMOD) Ceres first reorders the points together with the frames by
// constrained AMD, which scatters each host's points over the whole map:
// the same steps, but slower per LM iteration.
enum class SparseLibrary { kEigen, kSuiteSparse };
// "eigen" | "suite_sparse"; FromString is false on unknown.
std::string ToString(SparseLibrary library);
bool FromString(const std::string& name, SparseLibrary* library);

// ρ_R, ρ_t, ρ_a, ρ_b of eq. (8), each >= 0.
struct PenaltyWeights {
  double rotation = 0.0;
  double translation = 0.0;
  double a = 0.0;
  double b = 0.0;
};

// P_i^l of eq. (8) for one local frame.
struct FramePenalty {
  int64_t frame = 0;         // local frame index
  FrameParameters global{};  // Θ_i = (R_i, t_i, a_i, b_i), unit quaternion
  PenaltyWeights rho;
};

// P_i^l(Θ_i, θ_i^l) of eq. (8) for the local state `local`.
double FramePenaltyCost(const FramePenalty& penalty,
                        const FrameParameters& local);
// Σ P_i^l of eq. (8) over `penalties`, frames[i] being frame i's state.
double TotalPenaltyCost(const std::vector<FramePenalty>& penalties,
                        const std::vector<FrameParameters>& frames);

// The penalty block of `penalty` (read at every evaluation, so it must
// outlive the block): 14 residuals as in the file comment over one frame
// block. kAnalytic: Jacobian in FrameManifold's tangent convention;
// kAutodiff: ambient Jacobian for TrueFrameManifold. The caller owns it.
ceres::CostFunction* CreateFramePenaltyCostFunction(
    const FramePenalty* penalty, PhotometricJacobians jacobians);
constexpr int kPenaltyResiduals = 14;

// Everything a problem needs except the images, as plain data (what a
// worker receives). Local indices: frames 0..F-1, points 0..P-1.
struct PhotometricProblemData {
  Camera camera;
  std::vector<FrameParameters> frames;  // θ_i^l, initial state
  // Per point: host frame, host pattern constants (MakeHostPatch) and d_q.
  std::vector<int64_t> point_hosts;
  std::vector<HostPatch> patches;
  std::vector<double> inv_dist;
  // Per point: the host pixel the patch is made from (MakeHostPatches in
  // map_problem.h); may be left empty when the patches are given.
  std::vector<Eigen::Vector2d> host_pixels;
  // host must equal point_hosts[point]; weight is 1/n_iqj (eq. 6). Residual
  // blocks are added in this order: keep them grouped by host frame, then
  // by point, as a map lists them (a shuffled order is much slower).
  std::vector<PhotometricObservation> observations;
  std::vector<FramePenalty> penalties;   // at most one per frame
  std::vector<int64_t> constant_frames;  // frames held fixed
};

// The checks PhotometricProblem's constructor makes on its data (indices,
// sizes, weights, one image per target, min_inv_dist > 0; throws
// std::invalid_argument), then normalises the quaternions and raises
// inverse distances below min_inv_dist to it; returns how many it raised.
int64_t PreparePhotometricProblemData(PhotometricProblemData* data,
                                      const std::vector<const Image*>& images,
                                      double min_inv_dist);

// The linear system of one LM solve: threads, and how the reduced camera
// system is solved. Part of LmSolverOptions and of PhotometricSolveOptions.
struct LinearSystemOptions {
  int num_threads = 1;                                      // >= 1
  LinearSolver linear_solver = LinearSolver::kSparseSchur;  // solver kCeres
  SparseLibrary sparse_library = SparseLibrary::kEigen;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("num_threads", &num_threads, "threads of the LM solver, >= 1");
    v("linear_solver", &linear_solver,
      "sparse_schur | iterative_schur: Ceres' linear solver (solver: ceres)");
    v("sparse_library", &sparse_library,
      "eigen | suite_sparse: factors the reduced camera system (Eigen's "
      "simplicial LDLT or CHOLMOD; for ceres, with sparse_schur)");
  }
  bool Check(std::string* why) const;
};

// The LM solver's choices that pba and the workers' local updates share:
// declared once here, visited in place by PbaOptions and LocalUpdateOptions
// (config keys pba.num_threads, dpba.local.num_threads, ...).
struct LmSolverOptions {
  LinearSystemOptions linear_system;  // its keys in place
  PhotometricSolver solver = PhotometricSolver::kNative;
  double min_inv_dist = 1e-6;  // 1/m, lower bound of d_q, > 0

  template <class Visitor>
  void VisitFields(Visitor& v) {
    linear_system.VisitFields(v);
    v("solver", &solver,
      "native | ceres: the LM solver (ceres: the reference)");
    v("min_inv_dist", &min_inv_dist,
      "1/m, lower bound of the inverse distances, > 0");
  }
  bool Check(std::string* why) const;
};

struct PhotometricSolveOptions {
  int max_iterations = 10;  // LM iterations, >= 1
  // Stop after this many successful LM steps (suppl. B: 2); 0: no limit.
  int max_successful_iterations = 0;
  double initial_trust_region_radius = 1e4;  // 1/λ, > 0
  double function_tolerance = 1e-6;          // Ceres' meaning, >= 0
  double gradient_tolerance = 1e-10;         // >= 0
  double parameter_tolerance = 1e-8;         // >= 0
  // Threads, the Ceres path's linear solver (the native one always factors
  // the reduced camera system) and the library that factors that system
  // (for Ceres with kSparseSchur).
  LinearSystemOptions linear_system;
  // Evaluate the final state once more for the invalid-pixel counts.
  bool count_invalid_pixels = true;
  // With a bounded parameter (the lower bound on d_q) Ceres runs a
  // projected Armijo line search along every LM step, which shortens a step
  // that raises the cost instead of rejecting it. false: plain LM, such a
  // step is rejected and λ increased (max_num_line_search_step_size_
  // iterations = 0; the bounds still hold, Ceres clips every step to them).
  // The native solver runs the same search (armijo_line_search.h).
  bool line_search = true;

  bool Check(std::string* why) const;
};

struct PhotometricIterationRecord {
  int iteration = 0;          // 0: the initial state
  double time_seconds = 0.0;  // wall time since the minimiser started
  // Process CPU time (all threads) since the solve started; with ranks or
  // jobs sharing cores, the measure of the work done.
  double cpu_seconds = 0.0;
  double cost = 0.0;  // eq. (9) at the current state (2 × Ceres')
  // Eq. (9) at this iteration's candidate point: cost for an accepted step
  // and iteration 0, the rejected point's cost otherwise (the current one
  // for a step Ceres found invalid before evaluating it).
  double candidate_cost = 0.0;
  double step_norm = 0.0;            // |Δx| of this iteration's step (tangent)
  bool successful = false;           // step accepted (iteration 0: false)
  double trust_region_radius = 0.0;  // after this iteration's update
};

struct PhotometricCost {
  double photometric = 0.0;  // Σ w F (eq. 1, or the first sum of eq. 7)
  double penalty = 0.0;      // Σ P (eq. 8)
  int64_t num_valid = 0;     // pattern pixels
  int64_t num_out_of_image = 0;
  int64_t num_behind_camera = 0;
  double Total() const { return photometric + penalty; }
};

struct PhotometricSolveSummary {
  double initial_photometric_cost = 0.0;
  double initial_penalty_cost = 0.0;
  double final_photometric_cost = 0.0;
  double final_penalty_cost = 0.0;
  int num_iterations = 0;  // LM iterations, without iteration 0
  int num_successful_iterations = 0;
  // λ = 1/radius that the last successful step, and the successful step
  // with the smallest λ, were computed with (the radius before that
  // iteration's update); 0 without a successful step. Suppl. B takes the
  // next initial λ as min(1e-4, min_successful_lambda).
  double last_successful_lambda = 0.0;
  double min_successful_lambda = 0.0;
  std::vector<PhotometricIterationRecord> iterations;  // from iteration 0
  // Evaluations of all blocks, from iteration 0: cost-only ones (trial
  // points) and ones with Jacobians (accepted points).
  double evaluation_seconds = 0.0;           // both kinds
  double jacobian_evaluation_seconds = 0.0;  // the ones with Jacobians
  int num_residual_evaluations = 0;
  int num_jacobian_evaluations = 0;
  double linear_solver_seconds = 0.0;
  // The native solver's split of linear_solver_seconds: the points'
  // elimination onto the reduced camera system, its factorisation and
  // solve, the points' back-substitution (0 on the Ceres path).
  double schur_seconds = 0.0;
  double factorization_seconds = 0.0;
  double back_substitution_seconds = 0.0;
  // Ceres' preprocessing (reduced program, orderings, the Jacobian's
  // structure), once per Solve; part of iterations[0].time_seconds.
  double preprocessor_seconds = 0.0;
  double total_seconds = 0.0;  // Ceres' total, with preprocessing
  ceres::TerminationType termination_type = ceres::FAILURE;
  std::string message;
  // Invalid pattern pixels at the final state (count_invalid_pixels).
  int64_t num_out_of_image = 0;
  int64_t num_behind_camera = 0;

  // As Ceres' Solver::Summary: a failed solve, or one a callback stopped
  // as failed (Ceres then restores the start), is not usable.
  bool IsSolutionUsable() const {
    return termination_type == ceres::CONVERGENCE ||
           termination_type == ceres::NO_CONVERGENCE ||
           termination_type == ceres::USER_SUCCESS;
  }
};

class NativeSolver;
class PhotometricProblem;
// Called after every iteration, the problem at its current state.
using PhotometricIterationCallback =
    std::function<void(const PhotometricIterationRecord& record,
                       const PhotometricProblem& problem)>;

// Makes the cost function of one observation in place of the photometric
// one: 8 residuals over the same blocks (host frame, target frame, d_q),
// Jacobians in FrameManifold's convention. For benchmarks that time Ceres'
// own share of an LM iteration with a trivial residual.
using PhotometricCostFactory =
    std::function<std::unique_ptr<ceres::CostFunction>(
        const PhotometricObservation& observation)>;

class PhotometricProblem {
 public:
  // images[j] is frame j's image (not owned, must outlive the problem); it
  // may be null for a frame that is never a target. A non-positive or
  // non-finite inverse distance is an error naming the point; positive ones
  // below min_inv_dist (> 0, the lower bound keeping d_q positive) are
  // raised to it and counted (num_inv_dist_raised). The solver's structure
  // is built here, once (for kCeres the Ceres problem). The native solver
  // needs options.jacobians kAnalytic. make_cost, when set, replaces every
  // photometric block's cost function (kCeres and kAnalytic only). Throws
  // std::invalid_argument on inconsistent data or options.
  PhotometricProblem(PhotometricProblemData data,
                     std::vector<const Image*> images,
                     const PhotometricOptions& options, double min_inv_dist,
                     PhotometricSolver solver = PhotometricSolver::kNative,
                     const PhotometricCostFactory& make_cost = {});
  ~PhotometricProblem();
  PhotometricProblem(const PhotometricProblem&) = delete;
  PhotometricProblem& operator=(const PhotometricProblem&) = delete;

  // Runs LM from the current state, which it updates. Throws
  // std::invalid_argument on failed options.
  PhotometricSolveSummary Solve(
      const PhotometricSolveOptions& options,
      const PhotometricIterationCallback& on_iteration = {});

  // Costs of eq. (9) at the current state, evaluated without Ceres.
  PhotometricCost EvaluateCost(int num_threads = 1) const;
  // Ceres' cost ½ Σ f² of all blocks at the current state
  // (Problem::Evaluate); kCeres only (throws std::logic_error otherwise).
  double EvaluateCeresCost(int num_threads = 1);

  const std::vector<FrameParameters>& frames() const { return data_.frames; }
  const std::vector<double>& inv_dist() const { return data_.inv_dist; }
  // Overwrites all local variables (sizes must match; throws
  // std::invalid_argument otherwise). Inverse distances are checked and
  // raised as in the constructor, quaternions normalised.
  void SetState(const std::vector<FrameParameters>& frames,
                const std::vector<double>& inv_dist);
  // A state this problem had, restored bit for bit (a checkpoint's): the
  // values as given, without normalising; throws std::invalid_argument
  // unless the sizes match, every value is finite and every inverse
  // distance at least min_inv_dist.
  void RestoreState(const std::vector<FrameParameters>& frames,
                    const std::vector<double>& inv_dist);

  const std::vector<FramePenalty>& penalties() const { return data_.penalties; }
  // New target and weights of penalties()[k] (k < penalties().size()).
  void SetPenalty(size_t k, const FrameParameters& global,
                  const PenaltyWeights& rho);
  // The same weights for every penalty.
  void SetPenaltyWeights(const PenaltyWeights& rho);

  const PhotometricProblemData& data() const { return data_; }
  // Moves the data, at the current state, out of the problem, which may
  // only be destroyed afterwards.
  PhotometricProblemData ReleaseData() && { return std::move(data_); }
  const std::vector<const Image*>& images() const { return images_; }
  // Inverse distances raised to min_inv_dist so far (constructor and
  // SetState).
  int64_t num_inv_dist_raised() const { return num_inv_dist_raised_; }
  // Photometric and penalty terms.
  int64_t num_residual_blocks() const {
    return static_cast<int64_t>(data_.observations.size() +
                                data_.penalties.size());
  }
  PhotometricSolver solver() const { return solver_; }
  // Wall time the native solver took to build its structure (0 for kCeres,
  // whose preprocessing runs in every Solve: preprocessor_seconds).
  double structure_seconds() const;

 private:
  PhotometricProblemData data_;
  std::vector<const Image*> images_;
  PhotometricOptions options_;
  double min_inv_dist_;
  PhotometricSolver solver_;
  std::vector<PhotometricTarget> targets_;  // per frame
  std::unique_ptr<NativeSolver> native_;    // kNative
  // kCeres: the manifold shared by all frame blocks.
  std::unique_ptr<ceres::Manifold> manifold_;
  // The cost functions, not owned by problem_: analytic ones stored in
  // place (64 bytes each), the others on the heap.
  std::deque<PhotometricCostFunction> analytic_costs_;
  std::vector<std::unique_ptr<ceres::CostFunction>> owned_costs_;
  std::vector<bool> frame_in_problem_;
  std::vector<bool> point_in_problem_;
  std::unique_ptr<ceres::Problem> problem_;  // destroyed first
  int64_t num_inv_dist_raised_ = 0;
};

}  // namespace dpba
