// The decomposition of the whole-map problem (eq. 1) into cluster problems
// (paper sec. 4.1, suppl. B), from a partition F^l of the host frames:
//
// * scope C^l = F^l ∪ the targets of all points hosted in F^l (eq. 4);
// * for every i ∈ C^l, including pure target frames i ∈ C^l \ F^l, the
//   points P_i^l = {q ∈ P_i : Q_q ∩ C^l ≠ ∅} (eq. 5), each with the
//   residuals F_{i,q,j}, j ∈ Q_q^l = Q_q ∩ C^l;
// * every residual weighted by 1/n_iqj, the number of clusters it occurs in
//   (eq. 6), so that its copies' weights sum to 1 and, with the same state
//   in every copy, the weighted local costs sum to eq. (1);
// * shared frames (in >= 2 scopes) take part in consensus; single-copy
//   frames are purely local, with ρ = 0 (suppl. B);
// * points are never in consensus: for the global value of d_q, the cluster
//   whose F^l holds q's host owns q. A point without observations is in no
//   P_i^l and keeps its map value.
//
// Indices: frames and points are those of the whole problem
// (MakeCentralProblemData, i.e. map order); observations index the whole
// problem's observation list. Local indices are positions in a scope's
// ascending `frames` / `points` / `observations`, so a whole problem grouped
// by host frame, then point, gives local observations grouped the same way.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/geometry/image.h"
#include "common/photometric/map_problem.h"
#include "common/photometric/photometric_problem.h"

namespace dpba {

// One cluster's part of the decomposition, in whole-problem indices.
struct ClusterScope {
  int cluster = 0;                       // l
  std::vector<int64_t> frames;           // C^l (eq. 4), ascending
  std::vector<bool> frame_is_shared;     // per local frame: in >= 2 scopes
  std::vector<bool> frame_in_partition;  // per local frame: i ∈ F^l
  // Per local frame: its image is needed, as the target or the host of a
  // local residual (the worker makes the host patches, MakeHostPatches).
  std::vector<bool> frame_needs_image;
  std::vector<int64_t> points;       // ∪_{i ∈ C^l} P_i^l (eq. 5), ascending
  std::vector<bool> point_is_owned;  // per local point: host in F^l
  std::vector<int64_t> observations;  // cluster l's residuals, ascending
  std::vector<double> weights;        // per local observation: 1/n_iqj
  // κ of suppl. B: the average number of residuals a local frame variable
  // appears in, 2 |observations| / |C^l| (each residual has a host and a
  // target frame); 0 for an empty scope. The penalties ρ_• = κ α_• ρ0 use
  // one κ for the whole map instead (ConsensusKappa, consensus.h).
  double kappa = 0.0;
};

struct Decomposition {
  std::vector<ClusterScope> clusters;      // by cluster index l
  std::vector<int> copies_of_frame;        // m_i = |{l : i ∈ C^l}|
  std::vector<int> copies_of_observation;  // n_iqj (eq. 6); 0: in no cluster
  std::vector<int> owner_of_point;         // cluster of the host's F^l
  // Observations in no cluster (copies_of_observation 0), under the copies
  // bound only.
  int64_t num_dropped_observations = 0;
};

// Which clusters a residual F_{i,q,j} occurs in. kShared: every cluster
// whose scope holds both i and j, weighted 1/n_iqj (eq. 5-6). kOwner: only
// the cluster that owns q, weight 1, so that each cluster holds only the
// points it owns and the local costs at equal frames are eq. (1) split,
// with no free copy d_q^l of another cluster's point (docs/design.md
// "Residual assignment").
enum class ResidualAssignment { kShared, kOwner };
// "shared" | "owner"; FromString is false on unknown.
std::string ToString(ResidualAssignment residuals);
bool FromString(const std::string& name, ResidualAssignment* residuals);

// Decomposes `structure` by the partition cluster_of_frame (per frame, in
// [0, num_clusters); the hosts of F^l are the frames of cluster l), its
// residuals assigned by `residuals`. With
// max_copies_per_frame >= 1 (0: no bound) the scopes of eq. (4) are cut to
// at most that many copies per frame on average: the frames outside F^l
// that the fewest of l's own residuals reach leave C^l first; their
// residuals stay in the clusters that hold both of their frames, or are
// dropped (num_dropped_observations); the bound needs kShared. Throws
// std::invalid_argument on sizes or indices out of range, or a bound with
// kOwner.
Decomposition Decompose(
    const ProblemStructure& structure, const std::vector<int>& cluster_of_frame,
    int num_clusters, double max_copies_per_frame = 0.0,
    ResidualAssignment residuals = ResidualAssignment::kShared);
// The same on the structure of a whole problem's data.
Decomposition Decompose(
    const PhotometricProblemData& problem,
    const std::vector<int>& cluster_of_frame, int num_clusters,
    double max_copies_per_frame = 0.0,
    ResidualAssignment residuals = ResidualAssignment::kShared);

// A self-contained cluster problem: what a worker needs besides its images.
struct ClusterProblem {
  ClusterScope scope;
  // Local data in scope order: frames θ_i^l and d_q^l from the whole
  // problem's state, host pixels and host patches copied when the whole
  // problem has them (MakeMapProblemData has no patches: the worker makes
  // them from its images), observations weighted by the
  // whole problem's weight (1 in eq. 1) times 1/n_iqj,
  // one penalty per shared frame with Θ_i = the whole problem's state and
  // ρ = 0 (the consensus sets ρ = κ α ρ0), none for single-copy frames, no
  // constant frames.
  PhotometricProblemData data;
};

// Throws std::invalid_argument naming what keeps `scope` from describing
// `data`: a per-frame, per-point or per-observation list of another size
// than the data's (host pixels and patches may be empty), or an
// observation's point or target frame out of range or without an image
// (frame_needs_image). What a worker checks on a setup before it reads it,
// and LocalUpdate before it builds the local problem.
void CheckClusterProblem(const ClusterScope& scope,
                         const PhotometricProblemData& data);

// Cluster `cluster` of `decomposition`, made from `problem`, the whole
// problem it was decomposed from (e.g. MakeCentralProblemData).
ClusterProblem MakeClusterProblem(const PhotometricProblemData& problem,
                                  const Decomposition& decomposition,
                                  int cluster);
// The same without the observations (data.observations stays empty, for
// ClusterObservations to make in pieces), and with the cluster's scope moved
// out of the decomposition instead of copied: the decomposition's scope of
// `cluster` is left empty.
ClusterProblem TakeClusterProblemWithoutObservations(
    const PhotometricProblemData& problem, Decomposition* decomposition,
    int cluster);
// Observations [begin, end) of the cluster problem of `scope`, in local
// order and numbering, as MakeClusterProblem makes them. Throws
// std::invalid_argument on a range outside the scope's observations.
std::vector<PhotometricObservation> ClusterObservations(
    const PhotometricProblemData& problem, const ClusterScope& scope,
    size_t begin, size_t end);

// The images of a cluster problem, by local frame: pointers into the whole
// map's `images` (by frame index) for the frames that need one, null for
// the others. Nothing is copied.
std::vector<const Image*> ClusterImages(const ClusterScope& scope,
                                        const std::vector<Image>& images);

}  // namespace dpba
