// A native Levenberg-Marquardt solver for the problem of PhotometricProblem
// (eq. 9, or eq. 1 centrally), built for its shape: 8-dof frames
// (FrameManifold's tangent) and 1-dof points d_q, the points eliminated by
// the Schur complement onto the reduced camera system of the frames.
//
// Structure, computed once: the variable frame blocks (in some term and not
// constant), the points grouped by host, the block pattern of the reduced
// camera system (every pair of frames that see a common point, host-target
// and target-target) and its symbolic factorisation.
//
// Per LM iteration (Linearize): one pass over the points evaluates each
// observation's residuals and Jacobians with PhotometricCostFunction and
// accumulates the point's H_pp = J_dᵀJ_d, g_p = J_dᵀf, its coupling
// H_pf = J_dᵀJ_f to each of its frames, and the frame blocks H_ff, g_f;
// the penalty blocks of eq. (8) add to H_ff and g_f directly. Per point
// only H_pp, g_p and H_pf are kept (8 doubles per frame of the point), so
// a rejected step re-reduces at the new λ without evaluating again.
//
// Threads: the point pass runs on contiguous chunks of the points, each
// with its own frame sums (H_ff, g_f), added in chunk order; the Schur
// elimination runs by block column of S, each written by one thread with
// its points in a fixed order, so S does not depend on the thread count.
//
// The objective is Ceres' one, the same residual blocks: f are the
// Huber-reformulated residuals of photometric_residual.h (no loss
// function), and costs are Σ f², i.e. 2 × Ceres' cost (eq. 1 / eq. 9).
//
// LM as Ceres' TrustRegionMinimizer with LevenbergMarquardtStrategy, no
// Jacobi scaling and no line search (PhotometricSolveOptions::line_search
// false): (JᵀJ + λ D) δ = −Jᵀf with λ = 1/radius and D = diag(JᵀJ)
// clamped to [min_lm_diagonal, max_lm_diagonal], for the frames and the
// points alike; step quality ρ = actual / model decrease; the same
// radius update, tolerances and iteration records.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <ceres/cost_function.h>
#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "common/geometry/image.h"
#include "common/photometric/frame_manifold.h"
#include "common/photometric/photometric_problem.h"
#include "common/photometric/photometric_residual.h"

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

// The sparse Cholesky (LDLᵀ) of the reduced camera system: the pattern is
// analysed once, each LM step only factors numerically. The matrix holds
// the lower triangle; entries above the diagonal are ignored.
class ReducedCameraFactorization {
 public:
  void AnalyzePattern(const Eigen::SparseMatrix<double>& S);
  // false when the factorisation fails (not positive definite).
  bool Factorize(const Eigen::SparseMatrix<double>& S);
  Eigen::VectorXd Solve(const Eigen::VectorXd& rhs) const;

 private:
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> ldlt_;
};

class NativeSolver {
 public:
  // The data as PhotometricProblem takes it (same checks on indices and
  // sizes); inverse distances below min_inv_dist are raised to it and
  // quaternions normalised. images are not owned and must outlive the
  // solver. Throws std::invalid_argument on inconsistent data or options.
  NativeSolver(PhotometricProblemData data, std::vector<const Image*> images,
               const PhotometricOptions& options, double min_inv_dist,
               const NativeLmOptions& lm_options = {});

  // Runs LM from the current state, which it updates; the summary as the
  // Ceres path fills it (step_norm in the records is Ceres' ambient one).
  // options.num_threads threads share the point passes; the result depends
  // on their number only by round-off. linear_solver and sparse_library
  // do not apply (always ReducedCameraFactorization); preprocessor_seconds
  // stays 0, the structure being the constructor's (structure_seconds).
  // Throws std::invalid_argument on failed options.
  PhotometricSolveSummary Solve(const PhotometricSolveOptions& options);

  const std::vector<FrameParameters>& frames() const { return data_.frames; }
  const std::vector<double>& inv_dist() const { return data_.inv_dist; }
  const PhotometricProblemData& data() const { return data_; }
  // Wall time the constructor took to build the structure and analyse S.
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
  // and full diagonal blocks. Independent of num_threads.
  void Reduce(double lambda, int num_threads = 1);
  const Eigen::SparseMatrix<double>& reduced_matrix() const { return S_; }
  const Eigen::VectorXd& reduced_rhs() const { return b_; }
  // Reduce, factor, solve and back-substitute: δ of (JᵀJ + λ D) δ = −Jᵀf,
  // frame steps by frame block, point steps in problem_points() order;
  // false when the factorisation fails or the step is not finite.
  bool ComputeStep(double lambda, Eigen::VectorXd* frame_step,
                   Eigen::VectorXd* point_step, int num_threads = 1);

 private:
  PhotometricProblemData data_;
  std::vector<const Image*> images_;
  PhotometricOptions options_;
  double min_inv_dist_;
  NativeLmOptions lm_options_;
  double structure_seconds_ = 0.0;
  std::vector<PhotometricTarget> targets_;  // per frame
  // Per penalty, reading data_.penalties in place (analytic Jacobians).
  std::vector<std::unique_ptr<ceres::CostFunction>> penalty_costs_;

  // Structure.
  std::vector<int64_t> frame_block_;   // per frame, -1: not a variable
  std::vector<int64_t> block_frames_;  // per frame block, its frame
  std::vector<int64_t> points_;        // problem points, by host
  // Per problem point p: observations point_obs_[point_obs_begin_[p] ..
  // point_obs_begin_[p + 1]) and its distinct variable frame blocks
  // point_blocks_[point_block_begin_[p] .. point_block_begin_[p + 1]).
  std::vector<int64_t> point_obs_begin_, point_obs_;
  std::vector<int64_t> point_block_begin_, point_blocks_;
  // Per point_blocks_ entry (a slot), its problem point; per frame block b,
  // its slots block_slots_[block_slot_begin_[b] .. block_slot_begin_[b + 1]).
  std::vector<int64_t> slot_point_;
  std::vector<int64_t> block_slot_begin_, block_slots_;
  // Lower block pattern of S by block column c: row blocks
  // pair_rows_[pair_begin_[c] .. pair_begin_[c + 1]), sorted, first c.
  std::vector<int64_t> pair_begin_, pair_rows_;
  Eigen::SparseMatrix<double> S_;
  ReducedCameraFactorization factorization_;

  // The last linearisation.
  using Mat8 = Eigen::Matrix<double, kFrameTangentSize, kFrameTangentSize>;
  std::vector<Mat8, Eigen::aligned_allocator<Mat8>> H_ff_;  // per pair
  Eigen::VectorXd g_f_;             // per frame block, 8 each
  std::vector<double> H_pp_, g_p_;  // per problem point
  std::vector<double> H_pf_;        // 8 per point_blocks_ entry
  Eigen::VectorXd b_;
  // Damped H_pp + λ D_p of the last Reduce, per problem point.
  std::vector<double> H_pp_damped_;

  double fixed_penalty_cost() const;
  // The point pass of Linearize over problem points [begin, end): writes
  // their H_pp, g_p, H_pf and adds to the frame sums H_ff (per pair) and
  // g_f; returns their Σ f².
  double AccumulatePoints(size_t begin, size_t end, Mat8* H_ff,
                          Eigen::VectorXd* g_f);
  int64_t PairIndex(int64_t row_block, int64_t col_block) const;
  // Σ f² of the variable terms at a state (no Jacobians).
  double EvaluateCost(const std::vector<FrameParameters>& frames,
                      const std::vector<double>& inv_dist,
                      int num_threads) const;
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
