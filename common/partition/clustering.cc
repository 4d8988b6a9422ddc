#include "common/partition/clustering.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <queue>
#include <random>
#include <stdexcept>
#include <utility>

// SmartDigraph::addNode/addArc push partly uninitialised records; GCC 12
// flags that inside LEMON once it is inlined.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <lemon/network_simplex.h>
#include <lemon/smart_graph.h>
#pragma GCC diagnostic pop
#include <metis.h>

#include "common/util/enum_names.h"
#include "common/util/options.h"

namespace dpba {
namespace {

// The flow costs are D² scaled so that the largest is this (integers for
// the network simplex; the total cost stays far below 2^63).
constexpr double kMaxFlowCost = 1e9;
// Slack for the floor/ceil of the balance bounds (|F|/L (1 -+ b_tol) may
// land a rounding error off an integer).
constexpr double kBoundSlack = 1e-9;

// All-pairs shortest-path distances D(i, j), row-major, over edges weighted
// by the distance between the initial camera centres (world_from_cam
// translations, by frame), with the rule of the header for pairs without a
// path.
class GraphDistances {
 public:
  GraphDistances(const ObservationGraph& graph,
                 const std::vector<Vec3>& camera_centers)
      : num_frames_(static_cast<int>(graph.num_frames())),
        distance_(static_cast<size_t>(num_frames_) * num_frames_,
                  std::numeric_limits<double>::infinity()) {
    using QueueEntry = std::pair<double, int>;
    double largest_finite = 0.0;
    for (int source = 0; source < num_frames_; ++source) {
      double* row = &distance_[static_cast<size_t>(source) * num_frames_];
      std::priority_queue<QueueEntry, std::vector<QueueEntry>,
                          std::greater<QueueEntry>>
          queue;
      row[source] = 0.0;
      queue.emplace(0.0, source);
      while (!queue.empty()) {
        const auto [d, node] = queue.top();
        queue.pop();
        if (d > row[node]) continue;
        for (const ObservationGraphEdge& edge : graph.edges(node)) {
          const double candidate =
              d + (camera_centers[node] - camera_centers[edge.neighbor]).norm();
          if (candidate < row[edge.neighbor]) {
            row[edge.neighbor] = candidate;
            queue.emplace(candidate, edge.neighbor);
          }
        }
      }
      for (int j = 0; j < num_frames_; ++j) {
        if (std::isfinite(row[j])) {
          largest_finite = std::max(largest_finite, row[j]);
        }
      }
    }
    for (int i = 0; i < num_frames_; ++i) {
      for (int j = 0; j < num_frames_; ++j) {
        double& d = distance_[static_cast<size_t>(i) * num_frames_ + j];
        if (!std::isfinite(d)) {
          d = largest_finite + (camera_centers[i] - camera_centers[j]).norm();
        }
      }
    }
  }

  double Squared(int i, int j) const {
    const double d = distance_[static_cast<size_t>(i) * num_frames_ + j];
    return d * d;
  }

 private:
  int num_frames_;
  std::vector<double> distance_;
};

// 53 random bits as a double in [0, 1), the same on every platform.
double UniformUnit(std::mt19937_64* rng) {
  return static_cast<double>((*rng)() >> 11) * 0x1.0p-53;
}

// k-means++ on D: the first medoid uniformly, every further one with
// probability proportional to D² to the nearest medoid chosen so far.
std::vector<int> InitialMedoids(const GraphDistances& distances, int num_frames,
                                int num_clusters, int64_t seed) {
  std::mt19937_64 rng(static_cast<uint64_t>(seed));
  std::vector<int> medoids = {static_cast<int>(rng() % num_frames)};
  std::vector<double> nearest_squared(num_frames);
  for (int i = 0; i < num_frames; ++i) {
    nearest_squared[i] = distances.Squared(i, medoids[0]);
  }
  std::vector<bool> chosen(num_frames, false);
  chosen[medoids[0]] = true;
  while (static_cast<int>(medoids.size()) < num_clusters) {
    double total = 0.0;
    for (int i = 0; i < num_frames; ++i) {
      if (!chosen[i]) total += nearest_squared[i];
    }
    int next = -1;
    if (total > 0.0) {
      double remaining = UniformUnit(&rng) * total;
      for (int i = 0; i < num_frames; ++i) {
        if (chosen[i] || nearest_squared[i] <= 0.0) continue;
        next = i;
        remaining -= nearest_squared[i];
        if (remaining < 0.0) break;
      }
    }
    if (next < 0) {  // all remaining frames sit on medoids: the first of them
      next = static_cast<int>(std::find(chosen.begin(), chosen.end(), false) -
                              chosen.begin());
    }
    chosen[next] = true;
    medoids.push_back(next);
    for (int i = 0; i < num_frames; ++i) {
      nearest_squared[i] =
          std::min(nearest_squared[i], distances.Squared(i, next));
    }
  }
  return medoids;
}

// The assignment step (eq. 19) as a min-cost flow: every frame supplies one
// unit, sends it to a cluster at cost D²(i, μ_l), and every cluster passes
// between b_low and b_high units to the sink.
std::vector<int> AssignToMedoids(const GraphDistances& distances,
                                 const std::vector<int>& medoids,
                                 int num_frames, int b_low, int b_high) {
  const int num_clusters = static_cast<int>(medoids.size());
  double largest_cost = 0.0;
  for (int i = 0; i < num_frames; ++i) {
    for (int medoid : medoids) {
      largest_cost = std::max(largest_cost, distances.Squared(i, medoid));
    }
  }
  const double cost_scale =
      largest_cost > 0.0 ? kMaxFlowCost / largest_cost : 0.0;

  // The maps are made after the arcs: maps grown with the graph would hold
  // default values rather than their initial one.
  lemon::SmartDigraph graph;
  graph.reserveNode(num_frames + num_clusters + 1);
  graph.reserveArc(num_frames * num_clusters + num_clusters);
  std::vector<lemon::SmartDigraph::Node> frame_nodes(num_frames);
  std::vector<lemon::SmartDigraph::Node> cluster_nodes(num_clusters);
  for (auto& node : frame_nodes) node = graph.addNode();
  for (auto& node : cluster_nodes) node = graph.addNode();
  const lemon::SmartDigraph::Node sink = graph.addNode();
  std::vector<lemon::SmartDigraph::Arc> assignment_arcs;
  assignment_arcs.reserve(static_cast<size_t>(num_frames) * num_clusters);
  for (int i = 0; i < num_frames; ++i) {
    for (int l = 0; l < num_clusters; ++l) {
      assignment_arcs.push_back(graph.addArc(frame_nodes[i], cluster_nodes[l]));
    }
  }
  std::vector<lemon::SmartDigraph::Arc> sink_arcs(num_clusters);
  for (int l = 0; l < num_clusters; ++l) {
    sink_arcs[l] = graph.addArc(cluster_nodes[l], sink);
  }

  lemon::SmartDigraph::ArcMap<int64_t> lower(graph, 0);
  lemon::SmartDigraph::ArcMap<int64_t> upper(graph, 1);
  lemon::SmartDigraph::ArcMap<int64_t> cost(graph, 0);
  lemon::SmartDigraph::NodeMap<int64_t> supply(graph, 0);
  for (int i = 0; i < num_frames; ++i) {
    supply[frame_nodes[i]] = 1;
    for (int l = 0; l < num_clusters; ++l) {
      cost[assignment_arcs[static_cast<size_t>(i) * num_clusters + l]] =
          std::llround(distances.Squared(i, medoids[l]) * cost_scale);
    }
  }
  for (int l = 0; l < num_clusters; ++l) {
    lower[sink_arcs[l]] = b_low;
    upper[sink_arcs[l]] = b_high;
  }
  supply[sink] = -num_frames;

  lemon::NetworkSimplex<lemon::SmartDigraph, int64_t, int64_t> simplex(graph);
  simplex.lowerMap(lower).upperMap(upper).costMap(cost).supplyMap(supply);
  if (simplex.run() != decltype(simplex)::OPTIMAL) {
    throw std::logic_error("ClusterFrames: balanced assignment infeasible");
  }
  std::vector<int> cluster_of_frame(num_frames, -1);
  for (int i = 0; i < num_frames; ++i) {
    for (int l = 0; l < num_clusters; ++l) {
      const size_t arc = static_cast<size_t>(i) * num_clusters + l;
      if (simplex.flow(assignment_arcs[arc]) > 0) {
        cluster_of_frame[i] = l;
      }
    }
  }
  return cluster_of_frame;
}

// The medoid step (eq. 20): for every cluster the graph node with the least
// sum of D² to the cluster's frames (ties: the lower index). An empty
// cluster keeps its medoid.
void UpdateMedoids(const GraphDistances& distances,
                   const std::vector<int>& cluster_of_frame,
                   std::vector<int>* medoids) {
  const int num_frames = static_cast<int>(cluster_of_frame.size());
  std::vector<std::vector<int>> members(medoids->size());
  for (int i = 0; i < num_frames; ++i) {
    members[cluster_of_frame[i]].push_back(i);
  }
  for (size_t l = 0; l < members.size(); ++l) {
    if (members[l].empty()) continue;
    double best = std::numeric_limits<double>::infinity();
    for (int candidate = 0; candidate < num_frames; ++candidate) {
      double sum = 0.0;
      for (int i : members[l]) sum += distances.Squared(i, candidate);
      if (sum < best) {
        best = sum;
        (*medoids)[l] = candidate;
      }
    }
  }
}

double Objective(const GraphDistances& distances,
                 const std::vector<int>& cluster_of_frame,
                 const std::vector<int>& medoids) {
  double objective = 0.0;
  for (size_t i = 0; i < cluster_of_frame.size(); ++i) {
    objective +=
        distances.Squared(static_cast<int>(i), medoids[cluster_of_frame[i]]);
  }
  return objective;
}

// Component labels of the subgraph each cluster induces, by BFS in frame
// order; *component_sizes gets their sizes.
std::vector<int> LabelClusterComponents(
    const ObservationGraph& graph, const std::vector<int>& cluster_of_frame,
    std::vector<int>* component_sizes) {
  const int num_frames = static_cast<int>(graph.num_frames());
  std::vector<int> component(num_frames, -1);
  component_sizes->clear();
  std::vector<int> stack;
  for (int start = 0; start < num_frames; ++start) {
    if (component[start] >= 0) continue;
    const int label = static_cast<int>(component_sizes->size());
    component_sizes->push_back(0);
    component[start] = label;
    stack.push_back(start);
    while (!stack.empty()) {
      const int node = stack.back();
      stack.pop_back();
      ++(*component_sizes)[label];
      for (const ObservationGraphEdge& edge : graph.edges(node)) {
        if (component[edge.neighbor] < 0 &&
            cluster_of_frame[edge.neighbor] == cluster_of_frame[node]) {
          component[edge.neighbor] = label;
          stack.push_back(edge.neighbor);
        }
      }
    }
  }
  return component;
}

std::vector<int> MetisPartition(const ObservationGraph& graph, int num_clusters,
                                double balance_tolerance, int64_t seed,
                                bool connected) {
  const int num_frames = static_cast<int>(graph.num_frames());
  std::vector<idx_t> xadj = {0};
  std::vector<idx_t> adjncy;
  std::vector<idx_t> adjwgt;
  for (int64_t i = 0; i < num_frames; ++i) {
    for (const ObservationGraphEdge& edge : graph.edges(i)) {
      adjncy.push_back(edge.neighbor);
      adjwgt.push_back(static_cast<idx_t>(std::min<int64_t>(
          edge.num_residuals, std::numeric_limits<idx_t>::max())));
    }
    xadj.push_back(static_cast<idx_t>(adjncy.size()));
  }
  idx_t options[METIS_NOPTIONS];
  METIS_SetDefaultOptions(options);
  options[METIS_OPTION_SEED] = static_cast<idx_t>(seed);
  options[METIS_OPTION_CONTIG] = connected ? 1 : 0;
  idx_t num_vertices = num_frames;
  idx_t num_constraints = 1;
  idx_t num_parts = num_clusters;
  real_t imbalance = static_cast<real_t>(1.0 + balance_tolerance);
  idx_t edge_cut = 0;
  std::vector<idx_t> part(num_frames, 0);
  const int status = METIS_PartGraphKway(
      &num_vertices, &num_constraints, xadj.data(), adjncy.data(), nullptr,
      nullptr, adjwgt.data(), &num_parts, nullptr, &imbalance, options,
      &edge_cut, part.data());
  if (status != METIS_OK) {
    throw std::runtime_error(
        "ClusterFrames: METIS_PartGraphKway failed with "
        "status " +
        std::to_string(status));
  }
  return std::vector<int>(part.begin(), part.end());
}

}  // namespace

std::string ToString(ClusteringStrategy strategy) {
  return strategy == ClusteringStrategy::kKMeans ? "kmeans" : "metis";
}

bool FromString(const std::string& name, ClusteringStrategy* strategy) {
  return EnumFromName(name,
                      {ClusteringStrategy::kKMeans, ClusteringStrategy::kMetis},
                      strategy);
}

bool ClusteringOptions::Check(std::string* why) const {
  return CheckField(num_clusters >= 0, "num_clusters", ">= 0", num_clusters,
                    why) &&
         CheckField(balance_tolerance >= 0.0 && balance_tolerance < 1.0,
                    "balance_tolerance", "in [0, 1)", balance_tolerance, why) &&
         CheckField(max_iterations >= 1, "max_iterations", ">= 1",
                    max_iterations, why) &&
         CheckField(seed >= 0, "seed", ">= 0", seed, why) &&
         CheckField(
             max_copies_per_camera == 0.0 || max_copies_per_camera >= 1.0,
             "max_copies_per_camera", "0 or >= 1", max_copies_per_camera,
             why) &&
         CheckField(max_copies_per_camera == 0.0 ||
                        residuals == ResidualAssignment::kShared,
                    "residuals", "shared under max_copies_per_camera",
                    ToString(residuals), why);
}

std::vector<int> CountClusterComponents(
    const ObservationGraph& graph, const std::vector<int>& cluster_of_frame,
    int num_clusters) {
  std::vector<int> component_sizes;
  const std::vector<int> component =
      LabelClusterComponents(graph, cluster_of_frame, &component_sizes);
  std::vector<bool> counted(component_sizes.size(), false);
  std::vector<int> num_components(num_clusters, 0);
  for (int i = 0; i < graph.num_frames(); ++i) {
    if (!counted[component[i]]) {
      counted[component[i]] = true;
      ++num_components[cluster_of_frame[i]];
    }
  }
  return num_components;
}

std::vector<ComponentFusion> FuseDisconnectedComponents(
    const ObservationGraph& graph, int num_clusters,
    std::vector<int>* cluster_of_frame) {
  const int num_frames = static_cast<int>(graph.num_frames());
  std::vector<ComponentFusion> fusions;
  while (true) {
    std::vector<int> component_sizes;
    const std::vector<int> component =
        LabelClusterComponents(graph, *cluster_of_frame, &component_sizes);
    const int num_components = static_cast<int>(component_sizes.size());
    // Each cluster's largest component (labels follow the lowest frame, so
    // the first maximum is the one with the lower frame index).
    std::vector<int> largest(num_clusters, -1);
    std::vector<int> cluster_of_component(num_components, -1);
    for (int i = 0; i < num_frames; ++i) {
      const int c = component[i];
      const int l = (*cluster_of_frame)[i];
      if (cluster_of_component[c] >= 0) continue;
      cluster_of_component[c] = l;
      if (largest[l] < 0 || component_sizes[c] > component_sizes[largest[l]]) {
        largest[l] = c;
      }
    }
    // Residuals from every component into every other cluster.
    std::vector<std::map<int, int64_t>> residuals_to_cluster(num_components);
    for (int i = 0; i < num_frames; ++i) {
      for (const ObservationGraphEdge& edge : graph.edges(i)) {
        const int l = (*cluster_of_frame)[edge.neighbor];
        if (l != (*cluster_of_frame)[i]) {
          residuals_to_cluster[component[i]][l] += edge.num_residuals;
        }
      }
    }
    int chosen = -1;
    for (int c = 0; c < num_components; ++c) {
      const int l = cluster_of_component[c];
      if (c == largest[l] || residuals_to_cluster[c].empty()) continue;
      if (chosen < 0 || component_sizes[c] < component_sizes[chosen] ||
          (component_sizes[c] == component_sizes[chosen] &&
           l < cluster_of_component[chosen])) {
        chosen = c;
      }
    }
    if (chosen < 0) return fusions;
    int to_cluster = -1;
    int64_t most_residuals = 0;
    for (const auto& [l, num_residuals] : residuals_to_cluster[chosen]) {
      if (num_residuals > most_residuals) {
        most_residuals = num_residuals;
        to_cluster = l;
      }
    }
    fusions.push_back(
        {cluster_of_component[chosen], to_cluster, component_sizes[chosen]});
    for (int i = 0; i < num_frames; ++i) {
      if (component[i] == chosen) (*cluster_of_frame)[i] = to_cluster;
    }
  }
}

void BalanceBounds(int num_frames, int num_clusters, double balance_tolerance,
                   int* b_low, int* b_high) {
  const double average = static_cast<double>(num_frames) / num_clusters;
  *b_low = std::max(1, static_cast<int>(std::floor(
                           average * (1.0 - balance_tolerance) + kBoundSlack)));
  *b_high =
      std::max(*b_low, static_cast<int>(std::ceil(
                           average * (1.0 + balance_tolerance) - kBoundSlack)));
}

ClusteringResult ClusterFrames(const Map& map, const ClusteringOptions& options,
                               int num_workers) {
  return ClusterFrames(map, ObservationGraph(map), options, num_workers);
}

ClusteringResult ClusterFrames(const Map& map, const ObservationGraph& graph,
                               const ClusteringOptions& options,
                               int num_workers) {
  const auto start = std::chrono::steady_clock::now();
  std::string why;
  if (!options.Check(&why)) {
    throw std::invalid_argument("ClusteringOptions: " + why);
  }
  const int num_frames = static_cast<int>(map.frames.size());
  const int num_clusters =
      options.num_clusters > 0 ? options.num_clusters : num_workers;
  if (num_clusters < 1 || num_clusters > num_frames) {
    throw std::invalid_argument(
        "ClusterFrames: " + std::to_string(num_clusters) + " clusters for " +
        std::to_string(num_frames) + " frames");
  }
  if (graph.num_frames() != num_frames) {
    throw std::invalid_argument(
        "ClusterFrames: the graph has " + std::to_string(graph.num_frames()) +
        " frames, the map " + std::to_string(num_frames));
  }
  std::vector<Vec3> camera_centers(num_frames);
  for (int i = 0; i < num_frames; ++i) {
    camera_centers[i] = map.frames[i].cam_from_world.Inverse().translation;
  }
  const GraphDistances distances(graph, camera_centers);

  ClusteringResult result;
  result.strategy = options.strategy;
  result.num_clusters = num_clusters;
  BalanceBounds(num_frames, num_clusters, options.balance_tolerance,
                &result.b_low, &result.b_high);
  const std::vector<int> all_in_one(num_frames, 0);
  result.num_graph_components = CountClusterComponents(graph, all_in_one, 1)[0];

  std::vector<int> medoids;
  if (options.strategy == ClusteringStrategy::kKMeans) {
    medoids = InitialMedoids(distances, num_frames, num_clusters, options.seed);
    for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
      std::vector<int> assignment = AssignToMedoids(
          distances, medoids, num_frames, result.b_low, result.b_high);
      ++result.num_iterations;
      if (assignment == result.cluster_of_frame) {
        result.converged = true;
        break;
      }
      result.cluster_of_frame = std::move(assignment);
      UpdateMedoids(distances, result.cluster_of_frame, &medoids);
    }
  } else {
    result.cluster_of_frame =
        num_clusters == 1
            ? all_in_one
            : MetisPartition(graph, num_clusters, options.balance_tolerance,
                             options.seed, result.num_graph_components == 1);
    result.converged = true;
    medoids.assign(num_clusters, 0);
  }
  result.fusions =
      FuseDisconnectedComponents(graph, num_clusters, &result.cluster_of_frame);
  UpdateMedoids(distances, result.cluster_of_frame, &medoids);
  result.objective = Objective(distances, result.cluster_of_frame, medoids);
  const std::vector<int> num_components =
      CountClusterComponents(graph, result.cluster_of_frame, num_clusters);
  result.cluster_sizes.assign(num_clusters, 0);
  for (int l : result.cluster_of_frame) ++result.cluster_sizes[l];
  result.balanced = true;
  for (int l = 0; l < num_clusters; ++l) {
    result.balanced = result.balanced &&
                      result.cluster_sizes[l] >= result.b_low &&
                      result.cluster_sizes[l] <= result.b_high;
    result.num_disconnected_left += std::max(0, num_components[l] - 1);
  }
  for (int i = 0; i < num_frames; ++i) {
    for (const ObservationGraphEdge& edge : graph.edges(i)) {
      if (edge.neighbor > i && result.cluster_of_frame[edge.neighbor] !=
                                   result.cluster_of_frame[i]) {
        result.cut_residuals += edge.num_residuals;
      }
    }
  }
  result.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  return result;
}

}  // namespace dpba
