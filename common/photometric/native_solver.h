// A native Levenberg-Marquardt solver for the problem of PhotometricProblem
// (eq. 9, or eq. 1 centrally), built for its shape: 8-dof frames
// (FrameManifold's tangent) and 1-dof points d_q, the points eliminated by
// the Schur complement onto the reduced camera system of the frames.
// PhotometricProblem runs it (PhotometricSolver::kNative).
//
// Structure, computed once: the variable frame blocks (in some term and not
// constant), the points grouped by host frame, the block pattern of the
// reduced camera system (every pair of frames that see a common point,
// host-target and target-target) and its symbolic factorisation. State and
// penalties change in place between solves; the structure stays.
//
// Per LM iteration (Linearize): one pass over the host-target pairs (per
// host frame, its points' observations by target frame, in point order, so
// that each target image is read in one sweep) evaluates each observation's
// residuals with the target frame's Jacobian J_j and ∂f/∂d_q
// (EvaluatePhotometricPatch) and accumulates the point's H_pp = J_dᵀJ_d,
// g_p = J_dᵀf, its coupling H_pf = J_dᵀJ_f to each of its frames, and per
// pair J_jᵀJ_j and J_jᵀf. The host frame's Jacobian is J_i = M J_j with the
// pair's M (HostTargetPose::HostFromTarget), so the host's blocks follow
// once per pair, as DSO derives them: J_iᵀJ_i = M J_jᵀJ_j Mᵀ,
// J_jᵀJ_i = J_jᵀJ_j Mᵀ, J_iᵀf = M J_jᵀf, and per observation
// J_iᵀJ_d = M J_jᵀJ_d. The penalty blocks of eq. (8) add to H_ff and g_f
// directly. Per point only H_pp, g_p and H_pf are kept (8 doubles per frame
// of the point), so a rejected step re-reduces at the new λ without
// evaluating again.
//
// Threads share the work by task: the pair pass by host frame, each host's
// frame sums (its own block, and per target frame the target's block, the
// host-target block and the target's gradient) in a buffer of its own,
// added into H_ff and g_f in host order; the Schur elimination by block
// column of S, each column's points in a fixed order. Every sum is taken in
// an order fixed by the problem, so the results do not depend on the number
// of threads at all.
//
// The objective is Ceres' one, the same residual blocks: f are the
// Huber-reformulated residuals of photometric_residual.h (no loss
// function), and costs are Σ f², i.e. 2 × Ceres' cost (eq. 1 / eq. 9).
//
// LM as Ceres' TrustRegionMinimizer with LevenbergMarquardtStrategy and no
// Jacobi scaling, plain (PhotometricSolveOptions::line_search false, the
// local update) or with Ceres' projected Armijo line search along each step
// (line_search true, the central pba, as Ceres runs it with the bounds on
// d_q): (JᵀJ + λ D) δ = −Jᵀf with λ = 1/radius and D = diag(JᵀJ)
// clamped to [min_lm_diagonal, max_lm_diagonal], for the frames and the
// points alike; step quality ρ = actual / model decrease; the same
// radius update, tolerances and iteration records.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <ceres/cost_function.h>
#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "common/photometric/frame_manifold.h"
#include "common/photometric/photometric_problem.h"
#include "common/photometric/photometric_residual.h"
#include "common/photometric/reduced_camera_factorization.h"

namespace dpba {

// The constants of Ceres' LM that the Ceres path leaves at their defaults.
struct NativeLmOptions {
  double min_lm_diagonal = 1e-6;           // > 0, lower clamp of diag(JᵀJ)
  double max_lm_diagonal = 1e32;           // >= min_lm_diagonal
  double min_relative_decrease = 1e-3;     // > 0, ρ above it accepts a step
  double max_trust_region_radius = 1e16;   // > 0
  double min_trust_region_radius = 1e-32;  // > 0, smaller: converged
  // Failed factorisations or non-decreasing models in a row: a failure.
  int max_num_consecutive_invalid_steps = 5;  // >= 1

  bool Check(std::string* why) const;
};

class NativeSolver {
 public:
  // Solves over *data in place, the data checked and prepared by
  // PreparePhotometricProblemData; targets[j] is frame j's target. Neither
  // is owned; both must outlive the solver, with the observations, the
  // penalised and the constant frames unchanged (state and penalty values
  // may change between solves). Throws std::invalid_argument on failed
  // lm_options.
  NativeSolver(PhotometricProblemData* data,
               const std::vector<PhotometricTarget>* targets,
               double min_inv_dist, const NativeLmOptions& lm_options = {});

  // Runs LM from the current state, which it updates, calling on_iteration
  // (when set) after every iteration at its state; the summary as the
  // Ceres path fills it (step_norm in the records is Ceres' ambient one),
  // without the invalid-pixel counts. options.num_threads threads share
  // the work; sparse_library picks the factorisation (analysed once per
  // library); line_search adds Ceres' projected Armijo search along each
  // step; linear_solver does not apply (always the reduced camera
  // system). The structure is the constructor's
  // (structure_seconds); preprocessor_seconds is 0 but for the analysis of
  // a sparse library first used in this solve.
  // Throws std::invalid_argument on failed options.
  PhotometricSolveSummary Solve(
      const PhotometricSolveOptions& options,
      const std::function<void(const PhotometricIterationRecord&)>&
          on_iteration = {});

  // Wall time the constructor took to build the structure and analyse S
  // (for SparseLibrary::kEigen).
  double structure_seconds() const { return structure_seconds_; }

  // The unknowns: frame i's block (columns 8 b .. 8 b + 7 of the reduced
  // system), -1 for a constant frame or one in no term; the points in some
  // observation, in elimination order (grouped by host).
  int64_t frame_block(int64_t frame) const { return frame_block_[frame]; }
  int64_t num_frame_blocks() const {
    return static_cast<int64_t>(block_frames_.size());
  }
  const std::vector<int64_t>& problem_points() const { return points_; }

  // The steps of one LM iteration, public for the tests; num_threads >= 1.
  //
  // Evaluates and accumulates at the current state; returns Σ f² of the
  // terms over variable blocks (Ceres' reduced program: every photometric
  // term and the penalties of non-constant frames).
  double Linearize(int num_threads = 1);
  // The reduced camera system S δ_f = b of the last Linearize at λ:
  // S = H_ff + λ D_f − Σ_q H_fp (H_pp + λ D_p)⁻¹ H_pf,
  // b = −g_f + Σ_q H_fp (H_pp + λ D_p)⁻¹ g_p. S holds the lower triangle
  // and full diagonal blocks.
  void Reduce(double lambda, int num_threads = 1);
  const Eigen::SparseMatrix<double>& reduced_matrix() const { return S_; }
  const Eigen::VectorXd& reduced_rhs() const { return b_; }
  // Reduce, factor, solve and back-substitute: δ of (JᵀJ + λ D) δ = −Jᵀf,
  // frame steps by frame block, point steps in problem_points() order;
  // false when the factorisation fails or the step is not finite. Adds
  // the three parts' wall times to *timings when given.
  bool ComputeStep(double lambda, Eigen::VectorXd* frame_step,
                   Eigen::VectorXd* point_step, int num_threads = 1,
                   PhotometricSolveSummary* timings = nullptr);

 private:
  using Mat8 = Eigen::Matrix<double, kFrameTangentSize, kFrameTangentSize>;
  using Vec8 = Eigen::Matrix<double, kFrameTangentSize, 1>;
  template <class T>
  using AlignedVector = std::vector<T, Eigen::aligned_allocator<T>>;
  // One host's share of the frame sums: J_iᵀJ_i and J_iᵀf of its own block
  // (zero for a constant host), and per target frame j of its points
  // J_jᵀJ_j, J_jᵀJ_i (zero for a constant host) and J_jᵀf.
  struct HostSums {
    Mat8 H_host;
    Vec8 g_host;
  };
  struct TargetSums {
    Mat8 H_target;
    Mat8 H_target_host;
    Vec8 g_target;
  };

  PhotometricProblemData& data_;
  const std::vector<PhotometricTarget>& targets_;
  double min_inv_dist_;
  NativeLmOptions lm_options_;
  double structure_seconds_ = 0.0;
  // Per penalty, reading data_.penalties in place (analytic Jacobians).
  std::vector<std::unique_ptr<ceres::CostFunction>> penalty_costs_;

  // Structure.
  std::vector<int64_t> frame_block_;   // per frame, -1: not a variable
  std::vector<int64_t> block_frames_;  // per frame block, its frame
  std::vector<int64_t> points_;        // problem points, by host
  // Per problem point p: its distinct variable frame blocks
  // point_blocks_[point_block_begin_[p] .. point_block_begin_[p + 1]), its
  // host's first when the host is variable.
  std::vector<int64_t> point_block_begin_, point_blocks_;
  // Per point_blocks_ entry (a slot), its problem point; per frame block b,
  // its slots block_slots_[block_slot_begin_[b] .. block_slot_begin_[b + 1]).
  std::vector<int64_t> slot_point_;
  std::vector<int64_t> block_slot_begin_, block_slots_;
  // Per host group g (the problem points of one host frame): its host
  // frame, points points_[group_point_begin_[g] .. group_point_begin_[g +
  // 1]) and its host-target pairs, the distinct target frames of their
  // observations, group_targets_[group_target_begin_[g] ..
  // group_target_begin_[g + 1]), sorted. Per group_targets_ entry e, its
  // observations target_obs_[target_obs_begin_[e] .. target_obs_begin_[e +
  // 1]), in point order.
  struct TargetObservation {
    int64_t observation;  // index into data_.observations
    int64_t point;        // problem point
    int64_t target_slot;  // the target block's slot, -1: constant target
  };
  std::vector<int64_t> group_host_, group_point_begin_;
  std::vector<int64_t> group_target_begin_, group_targets_;
  std::vector<int64_t> target_obs_begin_;
  std::vector<TargetObservation> target_obs_;
  // Lower block pattern of S by block column c: row blocks
  // pair_rows_[pair_begin_[c] .. pair_begin_[c + 1]), sorted, first c.
  std::vector<int64_t> pair_begin_, pair_rows_;
  Eigen::SparseMatrix<double> S_;
  std::unique_ptr<ReducedCameraFactorization> factorization_;

  // The last linearisation.
  AlignedVector<Mat8> H_ff_;               // per pair
  Eigen::VectorXd g_f_;                    // per frame block, 8 each
  std::vector<double> H_pp_, g_p_;         // per problem point
  std::vector<double> H_pf_;               // 8 per point_blocks_ entry
  AlignedVector<HostSums> host_sums_;      // per host group
  AlignedVector<TargetSums> target_sums_;  // per group_targets_ entry
  std::vector<double> group_cost_;         // per host group
  Eigen::VectorXd b_;
  // Damped H_pp + λ D_p of the last Reduce, per problem point.
  std::vector<double> H_pp_damped_;

  double fixed_penalty_cost() const;
  // The pair pass of Linearize for host group g: writes its points' H_pp,
  // g_p, H_pf, its HostSums and TargetSums; returns its points' Σ f².
  double AccumulateGroup(size_t g);
  int64_t PairIndex(int64_t row_block, int64_t col_block) const;
  // Σ f² of the variable terms at a state (no Jacobians).
  double EvaluateCost(const std::vector<FrameParameters>& frames,
                      const std::vector<double>& inv_dist, int num_threads);
  // Σ f² of the variable terms at the candidate x ⊞ δ, or with
  // options.line_search at x ⊞ α δ from Ceres' projected Armijo search
  // along δ (cost: Σ f² at x); the candidate into *frames, *inv_dist.
  double EvaluateCandidate(const Eigen::VectorXd& frame_step,
                           const Eigen::VectorXd& point_step, double cost,
                           const PhotometricSolveOptions& options,
                           std::vector<FrameParameters>* frames,
                           std::vector<double>* inv_dist,
                           PhotometricSolveSummary* summary);
  // gᵀδ = (Jᵀf)ᵀδ at the last Linearize.
  double GradientDot(const Eigen::VectorXd& frame_step,
                     const Eigen::VectorXd& point_step) const;
  // Ceres' model decrease −2 gᵀδ − δᵀ JᵀJ δ (in Σ f² units).
  double ModelCostChange(const Eigen::VectorXd& frame_step,
                         const Eigen::VectorXd& point_step) const;
  // x ⊞ δ with d_q clipped to min_inv_dist (Ceres' Plus with bounds).
  void Plus(const Eigen::VectorXd& frame_step,
            const Eigen::VectorXd& point_step,
            std::vector<FrameParameters>* frames,
            std::vector<double>* inv_dist) const;
  // |x| and |x − y| over the variable blocks' ambient values.
  double StateNorm() const;
  double StateDistance(const std::vector<FrameParameters>& frames,
                       const std::vector<double>& inv_dist) const;
  // Ceres' gradient max norm |x − Plus(x, −g)|_∞ at the last Linearize.
  double GradientMaxNorm() const;
};

}  // namespace dpba
