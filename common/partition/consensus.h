// The consensus step of the distributed solver (paper sec. 4.2, suppl. B,
// Algorithm 1 lines 4-9; docs/design.md "Distributed formulation"), as pure
// functions over the local copies gathered on the master:
//
// * the global update, eq. (22)-(25): each consensus frame's Θ_i from its
//   gauge-transformed copies (the naive update, eq. 10, for identity
//   gauges);
// * the gauge update, eq. (26)-(37) with the corrected eq. (28)-(33) of
//   docs/design.md: each cluster's ξ^l minimising eq. (13) for fixed
//   globals;
// * the inner loop alternating both, and the gauge transform of a
//   cluster's local variables, eq. (11)-(12);
// * the penalty weights ρ_• = κ α_• ρ0 β^k with one κ for the whole map.
//
// Only consensus frames (copies in >= 2 scopes) take part: single-copy
// frames have ρ = 0 (suppl. B). All clusters share the same ρ, so the
// minimisers of eq. (10) and (13) are means (projected onto SO(3) for
// rotations) that do not depend on ρ.
//
// Frames are the paper's T_i = (R_i, t_i), cam_from_world
// (frame_manifold.h).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/geometry/geometry.h"
#include "common/partition/decomposition.h"
#include "common/photometric/frame_manifold.h"
#include "common/photometric/photometric_problem.h"

namespace dpba {

// The consensus step's options, for config section `dpba` (defaults from
// Table 4).
struct ConsensusOptions {
  double rho0 = 1e2;               // ρ0, base factor of ρ_•, > 0
  double alpha_rotation = 1.0;     // α_R, > 0
  double alpha_translation = 1.0;  // α_t, > 0
  double alpha_a = 1.0;            // α_a, > 0
  double alpha_b = 0.02;           // α_b, > 0
  double beta = 1.06;              // growth of ρ_• per outer iteration, >= 1
  int max_inner_iterations = 5;    // N_max^gauge: global/gauge rounds, >= 1
  bool gauge = true;               // false: nogauge, eq. (10) only
  // Multiplier updates of the copies (augmented Lagrangian); false: the
  // paper's pure penalty.
  bool multipliers = true;
  // The scale of a cluster is undetermined (s̃ = 1) when the Schur
  // denominator A22 − A12ᵀA12/n is at most this times A22, i.e. its
  // consensus camera centres coincide to this relative precision; [0, 1).
  double scale_tolerance = 1e-10;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("rho0", &rho0, "base factor rho0 of the penalty weights (Table 4), > 0");
    v("alpha_rotation", &alpha_rotation,
      "alpha_R: rho_R = kappa alpha_R rho0 beta^k, > 0");
    v("alpha_translation", &alpha_translation,
      "alpha_t: rho_t = kappa alpha_t rho0 beta^k, > 0");
    v("alpha_a", &alpha_a, "alpha_a: rho_a = kappa alpha_a rho0 beta^k, > 0");
    v("alpha_b", &alpha_b, "alpha_b: rho_b = kappa alpha_b rho0 beta^k, > 0");
    v("beta", &beta,
      "growth factor of the penalty weights per outer iteration, >= 1");
    v("max_inner_iterations", &max_inner_iterations,
      "rounds of global and gauge update per outer iteration, >= 1");
    v("gauge", &gauge,
      "gauge-aware consensus (eq. 13); false: nogauge, naive means (eq. 10)");
    v("multipliers", &multipliers,
      "scaled multipliers per copy (augmented Lagrangian, docs/design.md "
      "\"Multipliers\"); false: the paper's pure penalty");
    v("scale_tolerance", &scale_tolerance,
      "relative Schur denominator below which a cluster's gauge keeps scale "
      "1, [0, 1)");
  }
  bool Check(std::string* why) const;
};

// κ of suppl. B for the whole map: the mean number of residuals a local
// frame variable takes part in, over all local frame copies,
// Σ_l 2 |residuals of l| / Σ_l |C^l|; 0 without local frames.
double ConsensusKappa(const Decomposition& decomposition);

// ρ_• = κ α_• ρ0 β^k at outer iteration k >= 0 (suppl. B).
PenaltyWeights ConsensusPenaltyWeights(const ConsensusOptions& options,
                                       double kappa, int outer_iteration);

// The scaled dual u_i^l of one copy (docs/design.md "Multipliers"): the
// accumulated disagreement θ̃_i^l − Θ_i of eq. (8)'s penalty residuals, R as
// a 3x3 difference of rotation matrices.
struct CopyDual {
  Mat3 R = Mat3::Zero();
  Vec3 t = Vec3::Zero();
  double a = 0.0;
  double b = 0.0;
};

// The consensus frames S^l ⊆ C^l of one cluster and their local copies.
struct ClusterCopies {
  std::vector<int64_t> frames;         // global frame indices, distinct
  std::vector<FrameParameters> local;  // θ_i^l, per entry of `frames`
  // u_i^l per entry of `frames`; empty: all zero (the paper's penalty).
  std::vector<CopyDual> duals;
};

// The entries of `scope` that are shared (frame_is_shared), from the
// cluster's local frames in scope order. Throws std::invalid_argument when
// the sizes differ.
ClusterCopies MakeClusterCopies(const ClusterScope& scope,
                                const std::vector<FrameParameters>& local);

// The gauge ξ^l = (R̃, t̃, s̃, ã) of eq. (11)-(12); s̃ > 0.
struct Gauge {
  Mat3 R_tilde = Mat3::Identity();
  Vec3 t_tilde = Vec3::Zero();
  double s_tilde = 1.0;
  double a_tilde = 0.0;

  static Gauge Identity() { return Gauge(); }
};

// θ̃_i^l(θ_i^l, ξ^l) of eq. (11)-(12): R ← R R̃, t ← R t̃ + s̃ t (the old R),
// a ← a + ã, b unchanged.
FrameParameters ApplyGauge(const Gauge& gauge, const FrameParameters& local);
// The same on all of a cluster's local variables: every frame, and every
// inverse distance d ← d / s̃. Every relative pose T_j T_i⁻¹ keeps its
// rotation and has its translation scaled by s̃, camera-frame distances
// scale by s̃, and a_j − a_i is kept, so every photometric residual stays.
// Throws std::invalid_argument unless s̃ > 0.
void ApplyGauge(const Gauge& gauge, std::vector<FrameParameters>* frames,
                std::vector<double>* inv_dist);

// The penalty target of a copy with dual u: Θ − u, its rotation projected
// onto SO(3).
FrameParameters ShiftedTarget(const FrameParameters& global,
                              const CopyDual& dual);

// u ← scale u + (θ̃ − Θ) for every copy of `cluster`, θ̃ after `gauge`;
// scale = ρ_old / ρ_new keeps the unscaled multiplier ρ u. Sizes duals
// to the frames first.
void UpdateDuals(const Gauge& gauge,
                 const std::vector<FrameParameters>& globals, double scale,
                 ClusterCopies* cluster);

// How far the copies are from consensus: the RMS over all copies of
// eq. (8)'s residuals between θ̃_i^l (after the cluster's gauge) and Θ_i,
// R as the chord ‖R̃ − R‖_F and t in m (the primal residual of consensus
// ADMM); 0 without copies.
struct ConsensusResidual {
  double rotation = 0.0;
  double translation = 0.0;
};
ConsensusResidual ComputeConsensusResidual(
    const std::vector<ClusterCopies>& clusters,
    const std::vector<Gauge>& gauges,
    const std::vector<FrameParameters>& globals);

// Eq. (22)-(25): for every frame of `clusters` (each must be listed by >= 2
// clusters), R_i = Proj_SO3 of the mean of R_i^l R̃^l and t_i, a_i, b_i the
// means of the transformed copies; with identity gauges the naive update,
// eq. (10). Writes only those entries of *globals. Throws
// std::invalid_argument on mismatched sizes, a frame index outside
// *globals, a frame listed twice in a cluster or by only one cluster.
void UpdateGlobals(const std::vector<ClusterCopies>& clusters,
                   const std::vector<Gauge>& gauges,
                   std::vector<FrameParameters>* globals);

// One cluster's gauge update with its outcome.
struct GaugeUpdate {
  Gauge gauge;
  // Fewer than 2 consensus frames or a Schur denominator within
  // scale_tolerance of zero: s̃ = 1, the rest solved for it (identity for
  // no frames).
  bool degenerate = false;
  // The solved s̃ was <= 0 and was replaced by 1 (the rest solved for it).
  bool scale_fallback = false;
  // b_s / A_s of eq. (34)-(36) before the fallback; 1 when degenerate.
  double solved_s_tilde = 1.0;
};

// The ξ^l minimising eq. (13) over the consensus frames of `cluster` for
// fixed `globals` (indexed by global frame), docs/design.md's corrected
// eq. (26)-(37):
//   R̃ = Proj_SO3(Σ (R_i^l)ᵀ R_i),  ã = mean(a_i − a_i^l),
//   s̃ = (b2 − A12ᵀ b1 / n) / (A22 − A12ᵀ A12 / n),  t̃ = (b1 − A12 s̃) / n.
// Throws std::invalid_argument on mismatched sizes or a frame index
// outside `globals`.
GaugeUpdate UpdateGauge(const ClusterCopies& cluster,
                        const std::vector<FrameParameters>& globals,
                        double scale_tolerance);

struct ConsensusResult {
  // By global frame (num_frames entries): Θ_i of the consensus frames;
  // the others are the identity pose with a = b = 0.
  std::vector<FrameParameters> globals;
  std::vector<Gauge> gauges;  // ξ^l per cluster; identity with gauge = false
  int num_rounds = 0;         // global updates made
  // Clusters whose scale was undetermined (it depends on the local copies
  // only, so it is the same in every round).
  int num_degenerate_clusters = 0;
  // Gauge updates whose s̃ <= 0 was replaced by 1, over rounds and clusters.
  int num_scale_fallbacks = 0;
};

// Lines 4-7 of Algorithm 1 from identity gauges: max_inner_iterations
// rounds of UpdateGlobals then UpdateGauge of every cluster; with
// options.gauge false one naive global update (eq. 10). The caller then
// transforms each cluster's local variables by its gauge (ApplyGauge).
// Throws std::invalid_argument on failed options or the input errors of
// UpdateGlobals (frame indices must be below num_frames).
ConsensusResult RunConsensus(const ConsensusOptions& options,
                             const std::vector<ClusterCopies>& clusters,
                             int64_t num_frames);

}  // namespace dpba
