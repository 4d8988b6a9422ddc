// Partition of a map's host frames into clusters F^l (paper sec. 3.3,
// suppl. A), as the input of the decomposition into cluster problems.
//
// Both strategies work on the observation graph (suppl. eq. 15-16), whose
// nodes are all frames of the map:
//
// * kmeans: balanced on-graph k-means. D(i, j) is the shortest-path distance
//   with the Euclidean distance between the initial camera centres as edge
//   weight (Dijkstra from every node). Assignment (eq. 19) and medoid (eq.
//   20) steps alternate from a seeded k-means++ initialisation until the
//   assignment is a fixed point or max_iterations is reached. The
//   assignment under the hard bounds b_low <= |F^l| <= b_high (eq. 17) is a
//   transportation problem solved exactly as a min-cost flow (LEMON's
//   network simplex), with the costs D² quantised to 1e-9 of the largest
//   one (the simplex needs integer costs). The medoid step is an exhaustive
//   search over all graph nodes.
// * metis: METIS_PartGraphKway on the same graph, edges weighted by the
//   number of residuals between the two frames, imbalance 1 + b_tol (METIS
//   has no lower bound) and contiguous parts when the graph is connected.
//
// Bounds: b_low = max(1, floor(|F|/L (1 - b_tol))), b_high = ceil(|F|/L
// (1 + b_tol)) (Table 4). Both are integers with L b_low <= |F| <=
// L b_high, so the assignment is always feasible.
//
// Several graph components: frames of different components have no path;
// their D is taken as the largest finite D plus the Euclidean distance of
// the centres, farther than any path. So k-means keeps components apart
// where the balance allows, and splits across components by proximity.
//
// Post-processing, for both strategies: while a cluster induces a
// disconnected subgraph, its smallest component that is not the cluster's
// largest and has a graph neighbour in another cluster is fused into the
// neighbouring cluster it shares the most residuals with (the smallest such
// component over all clusters first; ties: lower cluster, then lower frame
// index). A component without such a neighbour is a whole graph component;
// it stays and is counted in num_disconnected_left. Fusions may break the
// balance bounds; `balanced` reports whether they still hold.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/map/map.h"
#include "common/map/observation_graph.h"
#include "common/partition/decomposition.h"

namespace dpba {

enum class ClusteringStrategy { kKMeans, kMetis };
// "kmeans" | "metis"; FromString is false on unknown.
std::string ToString(ClusteringStrategy strategy);
bool FromString(const std::string& name, ClusteringStrategy* strategy);

// Config section `clustering`.
struct ClusteringOptions {
  ClusteringStrategy strategy = ClusteringStrategy::kKMeans;
  int num_clusters = 0;            // L, >= 0; 0: one cluster per worker
  double balance_tolerance = 0.1;  // b_tol of Table 4, [0, 1)
  int max_iterations = 100;        // k-means alternations, >= 1
  int64_t seed = 1;                // k-means++ and METIS seed, >= 0
  // Σ_l |C^l| / |F| at most, 0 or >= 1; 0: the scopes of eq. (4) as they
  // come (Decompose).
  double max_copies_per_camera = 0.0;
  // The clusters each residual occurs in (Decompose).
  ResidualAssignment residuals = ResidualAssignment::kShared;

  template <class Visitor>
  void VisitFields(Visitor& v) {
    v("strategy", &strategy,
      "kmeans (balanced on-graph k-means, suppl. A) | metis");
    v("num_clusters", &num_clusters,
      "number of clusters L, >= 0; 0: one per worker");
    v("balance_tolerance", &balance_tolerance,
      "b_tol of Table 4, [0, 1): cluster sizes within |F|/L (1 -+ b_tol)");
    v("max_iterations", &max_iterations,
      "k-means assignment/medoid alternations, >= 1");
    v("seed", &seed, "seed of the k-means++ initialisation and METIS, >= 0");
    v("max_copies_per_camera", &max_copies_per_camera,
      "0 (no bound) or >= 1: at most this many copies per camera on "
      "average; the frames outside a cluster that the fewest of its "
      "residuals reach leave its scope first, their residuals kept in the "
      "clusters that hold both frames or dropped (counted)");
    v("residuals", &residuals,
      "shared (every cluster that holds both frames, weighted 1/n, eq. 6) | "
      "owner (only the cluster of the point's host: no copy of a point in "
      "another cluster; needs max_copies_per_camera 0)");
  }
  bool Check(std::string* why) const;
};

// Connected components of the subgraph each cluster induces (0 for an empty
// cluster). cluster_of_frame[i] in [0, num_clusters).
std::vector<int> CountClusterComponents(
    const ObservationGraph& graph, const std::vector<int>& cluster_of_frame,
    int num_clusters);

// One step of the connectivity post-processing: a component of
// `from_cluster` moved into `to_cluster`.
struct ComponentFusion {
  int from_cluster = 0;
  int to_cluster = 0;
  int num_frames = 0;
};

// The post-processing of the file comment, in place.
std::vector<ComponentFusion> FuseDisconnectedComponents(
    const ObservationGraph& graph, int num_clusters,
    std::vector<int>* cluster_of_frame);

struct ClusteringResult {
  ClusteringStrategy strategy = ClusteringStrategy::kKMeans;
  int num_clusters = 0;               // L
  std::vector<int> cluster_of_frame;  // per map.frames index, in [0, L)
  std::vector<int> cluster_sizes;     // |F^l|, after the fusions
  int b_low = 0;                      // bounds of eq. (17)
  int b_high = 0;
  bool balanced = false;   // b_low <= |F^l| <= b_high for all l
  int num_iterations = 0;  // k-means assignment steps (metis: 0)
  bool converged = false;  // k-means fixed point (metis: true)
  // Eq. (18) in m² for the final cluster_of_frame, each cluster with its
  // best medoid (eq. 20).
  double objective = 0.0;
  int64_t cut_residuals = 0;  // residuals between different F^l
  int num_graph_components = 0;
  std::vector<ComponentFusion> fusions;
  int num_disconnected_left = 0;  // Σ_l (components of F^l - 1) at the end
  double seconds = 0.0;           // wall time of ClusterFrames
};

// b_low and b_high of the file comment for num_frames >= num_clusters >= 1.
void BalanceBounds(int num_frames, int num_clusters, double balance_tolerance,
                   int* b_low, int* b_high);

// Partitions the frames of `map` into L = options.num_clusters clusters (or
// num_workers when that is 0). Throws std::invalid_argument on failed options
// or unless 1 <= L <= number of frames, std::runtime_error when METIS fails.
ClusteringResult ClusterFrames(const Map& map, const ClusteringOptions& options,
                               int num_workers);
// The same with the map's observation graph, when the caller needs it too.
ClusteringResult ClusterFrames(const Map& map, const ObservationGraph& graph,
                               const ClusteringOptions& options,
                               int num_workers);

}  // namespace dpba
