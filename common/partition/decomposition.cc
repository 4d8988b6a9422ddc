#include "common/partition/decomposition.h"

#include <algorithm>
#include <functional>
#include <queue>
#include <stdexcept>
#include <string>
#include <tuple>
#include <unordered_map>
#include <utility>

#include "common/util/enum_names.h"

namespace dpba {
namespace {

// Local index of `global` in the ascending `globals` (present by
// construction).
int64_t LocalIndex(const std::vector<int64_t>& globals, int64_t global) {
  return std::lower_bound(globals.begin(), globals.end(), global) -
         globals.begin();
}

// The copies bound: takes frames outside F^l out of the scopes C^l until
// Σ_l |C^l| <= max_copies_per_frame |F|, greedily: each time the largest
// scope gives up the frame whose removal leaves the fewest residuals in no
// cluster, then the one the fewest of l's own residuals (hosted in F^l)
// reach. A residual F_{i,q,j} is in every cluster that holds i and j
// (eq. 6), so it is lost only when the last of them drops one of the two.
// A frame's own cluster keeps it.
void BoundCopies(double max_copies_per_frame,
                 const std::vector<PhotometricObservation>& observations,
                 const std::vector<int>& cluster_of_frame,
                 std::vector<std::vector<bool>>* in_scope) {
  const auto num_frames = static_cast<int64_t>(cluster_of_frame.size());
  const auto num_clusters = static_cast<int>(in_scope->size());
  // Per frame pair {a, b} with residuals: how many, and in how many scopes
  // both frames are.
  struct FramePair {
    int64_t residuals = 0;
    int coverage = 0;
  };
  std::unordered_map<int64_t, FramePair> pairs;
  const auto key = [num_frames](int64_t a, int64_t b) {
    return std::min(a, b) * num_frames + std::max(a, b);
  };
  std::vector<std::vector<int64_t>> neighbours(num_frames);
  // reach[l][j]: residuals hosted in F^l with target j.
  std::vector<std::vector<int64_t>> reach(num_clusters,
                                          std::vector<int64_t>(num_frames, 0));
  for (const PhotometricObservation& obs : observations) {
    ++reach[cluster_of_frame[obs.host]][obs.target];
    FramePair& pair = pairs[key(obs.host, obs.target)];
    if (pair.residuals++ == 0) {
      neighbours[obs.host].push_back(obs.target);
      neighbours[obs.target].push_back(obs.host);
    }
  }
  for (auto& [k, pair] : pairs) {
    const int64_t a = k / num_frames, b = k % num_frames;
    for (int l = 0; l < num_clusters; ++l) {
      pair.coverage += (*in_scope)[l][a] && (*in_scope)[l][b];
    }
  }
  // The residuals that taking j out of C^l leaves in no cluster.
  const auto lost_by = [&](int l, int64_t j) {
    int64_t lost = 0;
    for (int64_t i : neighbours[j]) {
      const FramePair& pair = pairs.at(key(i, j));
      if ((*in_scope)[l][i] && pair.coverage == 1) lost += pair.residuals;
    }
    return lost;
  };
  // Candidates by (-|C^l|, lost, reach, cluster, frame), smallest first:
  // the largest scope gives up a frame, so that the scopes stay balanced,
  // the one that loses the fewest residuals. The key only grows as frames
  // leave, so a candidate whose recomputed key is unchanged is the best.
  using Candidate = std::tuple<int64_t, int64_t, int64_t, int, int64_t>;
  std::priority_queue<Candidate, std::vector<Candidate>, std::greater<>> queue;
  std::vector<int64_t> scope_size(num_clusters, 0);
  for (int l = 0; l < num_clusters; ++l) {
    for (int64_t j = 0; j < num_frames; ++j) scope_size[l] += (*in_scope)[l][j];
  }
  int64_t num_copies = 0;
  for (int l = 0; l < num_clusters; ++l) {
    num_copies += scope_size[l];
    for (int64_t j = 0; j < num_frames; ++j) {
      if ((*in_scope)[l][j] && cluster_of_frame[j] != l) {
        queue.emplace(-scope_size[l], lost_by(l, j), reach[l][j], l, j);
      }
    }
  }
  const double max_copies =
      max_copies_per_frame * static_cast<double>(num_frames);
  while (static_cast<double>(num_copies) > max_copies && !queue.empty()) {
    const Candidate candidate = queue.top();
    queue.pop();
    const auto [minus_size, lost, frame_reach, l, j] = candidate;
    const Candidate now{-scope_size[l], lost_by(l, j), frame_reach, l, j};
    if (now != candidate) {
      queue.push(now);
      continue;
    }
    for (int64_t i : neighbours[j]) {
      if ((*in_scope)[l][i]) --pairs.at(key(i, j)).coverage;
    }
    (*in_scope)[l][j] = false;
    --scope_size[l];
    --num_copies;
  }
}

Decomposition DecomposeStructure(
    int64_t num_frames, const std::vector<int64_t>& point_hosts,
    const std::vector<PhotometricObservation>& observations,
    const std::vector<int>& cluster_of_frame, int num_clusters,
    double max_copies_per_frame, ResidualAssignment residuals) {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("Decompose: " + what);
  };
  if (num_clusters < 1) fail("need at least one cluster");
  if (!(max_copies_per_frame == 0.0 || max_copies_per_frame >= 1.0)) {
    fail("max_copies_per_frame must be 0 (no bound) or >= 1");
  }
  if (max_copies_per_frame > 0.0 && residuals == ResidualAssignment::kOwner) {
    fail("the copies bound needs the residuals shared");
  }
  if (static_cast<int64_t>(cluster_of_frame.size()) != num_frames) {
    fail("need one cluster per frame");
  }
  for (int l : cluster_of_frame) {
    if (l < 0 || l >= num_clusters) fail("cluster index out of range");
  }
  const int64_t num_points = static_cast<int64_t>(point_hosts.size());
  for (int64_t host : point_hosts) {
    if (host < 0 || host >= num_frames) fail("point host out of range");
  }
  for (const PhotometricObservation& obs : observations) {
    if (obs.point < 0 || obs.point >= num_points || obs.target < 0 ||
        obs.target >= num_frames || obs.host != point_hosts[obs.point]) {
      fail("observation with an invalid point, host or target");
    }
  }

  // Scopes C^l (eq. 4): each frame in its own cluster, every target in the
  // cluster of its point's host.
  std::vector<std::vector<bool>> in_scope(num_clusters,
                                          std::vector<bool>(num_frames, false));
  for (int64_t i = 0; i < num_frames; ++i) {
    in_scope[cluster_of_frame[i]][i] = true;
  }
  for (const PhotometricObservation& obs : observations) {
    in_scope[cluster_of_frame[obs.host]][obs.target] = true;
  }
  if (max_copies_per_frame > 0.0) {
    BoundCopies(max_copies_per_frame, observations, cluster_of_frame,
                &in_scope);
  }
  Decomposition decomposition;
  decomposition.clusters.resize(num_clusters);
  decomposition.copies_of_frame.assign(num_frames, 0);
  std::vector<std::vector<int>> scopes_of_frame(num_frames);
  for (int l = 0; l < num_clusters; ++l) {
    ClusterScope& scope = decomposition.clusters[l];
    scope.cluster = l;
    for (int64_t i = 0; i < num_frames; ++i) {
      if (!in_scope[l][i]) continue;
      scope.frames.push_back(i);
      scopes_of_frame[i].push_back(l);
      ++decomposition.copies_of_frame[i];
    }
  }

  // With j ∈ C^l, Q_q^l ≠ ∅, so q ∈ P_i^l whenever i ∈ C^l (eq. 5): F_{i,q,j}
  // occurs in cluster l exactly when i and j are both in C^l, and n_iqj
  // counts those l (eq. 6); under the copies bound it may be in none. With
  // kOwner it occurs only in the cluster of its host (whose scope holds j,
  // eq. 4). Counted first, so that each cluster's list is allocated at its
  // size.
  const auto holds = [&](int l, const PhotometricObservation& obs) {
    return in_scope[l][obs.target] &&
           (residuals == ResidualAssignment::kShared ||
            l == cluster_of_frame[obs.host]);
  };
  decomposition.copies_of_observation.assign(observations.size(), 0);
  std::vector<size_t> num_local_observations(num_clusters, 0);
  for (const PhotometricObservation& obs : observations) {
    for (int l : scopes_of_frame[obs.host]) {
      num_local_observations[l] += holds(l, obs) ? 1 : 0;
    }
  }
  for (int l = 0; l < num_clusters; ++l) {
    decomposition.clusters[l].observations.reserve(num_local_observations[l]);
  }
  for (size_t n = 0; n < observations.size(); ++n) {
    const PhotometricObservation& obs = observations[n];
    for (int l : scopes_of_frame[obs.host]) {
      if (!holds(l, obs)) continue;
      decomposition.clusters[l].observations.push_back(static_cast<int64_t>(n));
      ++decomposition.copies_of_observation[n];
    }
  }
  decomposition.num_dropped_observations =
      std::count(decomposition.copies_of_observation.begin(),
                 decomposition.copies_of_observation.end(), 0);

  decomposition.owner_of_point.resize(num_points);
  for (int64_t q = 0; q < num_points; ++q) {
    decomposition.owner_of_point[q] = cluster_of_frame[point_hosts[q]];
  }
  for (ClusterScope& scope : decomposition.clusters) {
    const size_t num_local_frames = scope.frames.size();
    scope.frame_is_shared.resize(num_local_frames);
    scope.frame_in_partition.resize(num_local_frames);
    scope.frame_needs_image.assign(num_local_frames, false);
    for (size_t k = 0; k < num_local_frames; ++k) {
      const int64_t i = scope.frames[k];
      scope.frame_is_shared[k] = decomposition.copies_of_frame[i] >= 2;
      scope.frame_in_partition[k] = cluster_of_frame[i] == scope.cluster;
    }
    scope.weights.reserve(scope.observations.size());
    for (int64_t n : scope.observations) {
      const PhotometricObservation& obs = observations[n];
      // A point's observations are listed together (MakeProblemStructure).
      if (scope.points.empty() || scope.points.back() != obs.point) {
        scope.points.push_back(obs.point);
      }
      scope.weights.push_back(1.0 / decomposition.copies_of_observation[n]);
      scope.frame_needs_image[LocalIndex(scope.frames, obs.target)] = true;
      scope.frame_needs_image[LocalIndex(scope.frames, obs.host)] = true;
    }
    std::sort(scope.points.begin(), scope.points.end());
    scope.points.erase(std::unique(scope.points.begin(), scope.points.end()),
                       scope.points.end());
    scope.points.shrink_to_fit();
    scope.point_is_owned.resize(scope.points.size());
    for (size_t k = 0; k < scope.points.size(); ++k) {
      scope.point_is_owned[k] =
          decomposition.owner_of_point[scope.points[k]] == scope.cluster;
    }
    scope.kappa = num_local_frames == 0
                      ? 0.0
                      : 2.0 * static_cast<double>(scope.observations.size()) /
                            static_cast<double>(num_local_frames);
  }
  return decomposition;
}

}  // namespace

std::string ToString(ResidualAssignment residuals) {
  return residuals == ResidualAssignment::kShared ? "shared" : "owner";
}

bool FromString(const std::string& name, ResidualAssignment* residuals) {
  return EnumFromName(name,
                      {ResidualAssignment::kShared, ResidualAssignment::kOwner},
                      residuals);
}

Decomposition Decompose(const ProblemStructure& structure,
                        const std::vector<int>& cluster_of_frame,
                        int num_clusters, double max_copies_per_frame,
                        ResidualAssignment residuals) {
  return DecomposeStructure(structure.num_frames, structure.point_hosts,
                            structure.observations, cluster_of_frame,
                            num_clusters, max_copies_per_frame, residuals);
}

Decomposition Decompose(const PhotometricProblemData& problem,
                        const std::vector<int>& cluster_of_frame,
                        int num_clusters, double max_copies_per_frame,
                        ResidualAssignment residuals) {
  return DecomposeStructure(static_cast<int64_t>(problem.frames.size()),
                            problem.point_hosts, problem.observations,
                            cluster_of_frame, num_clusters,
                            max_copies_per_frame, residuals);
}

void CheckClusterProblem(const ClusterScope& scope,
                         const PhotometricProblemData& data) {
  const std::string where = "cluster " + std::to_string(scope.cluster) + ": ";
  const size_t num_frames = scope.frames.size();
  const size_t num_points = scope.points.size();
  const auto sized = [](size_t size, size_t expected, bool may_be_empty) {
    return size == expected || (may_be_empty && size == 0);
  };
  if (!sized(data.frames.size(), num_frames, false) ||
      !sized(scope.frame_is_shared.size(), num_frames, false) ||
      !sized(scope.frame_in_partition.size(), num_frames, false) ||
      !sized(scope.frame_needs_image.size(), num_frames, false)) {
    throw std::invalid_argument(where +
                                "the per-frame lists differ in size "
                                "from the scope's " +
                                std::to_string(num_frames) + " frames");
  }
  if (!sized(data.inv_dist.size(), num_points, false) ||
      !sized(data.point_hosts.size(), num_points, false) ||
      !sized(scope.point_is_owned.size(), num_points, false) ||
      !sized(data.host_pixels.size(), num_points, true) ||
      !sized(data.patches.size(), num_points, true)) {
    throw std::invalid_argument(where +
                                "the per-point lists differ in size "
                                "from the scope's " +
                                std::to_string(num_points) + " points");
  }
  if (!sized(data.observations.size(), scope.observations.size(), false) ||
      !sized(scope.weights.size(), scope.observations.size(), false)) {
    throw std::invalid_argument(
        where + "the per-observation lists differ in size from the scope's " +
        std::to_string(scope.observations.size()) + " observations");
  }
  const auto has_image = [&](int64_t frame) {
    return frame >= 0 && frame < static_cast<int64_t>(num_frames) &&
           scope.frame_needs_image[frame];
  };
  for (int64_t host : data.point_hosts) {
    if (!has_image(host)) {
      throw std::invalid_argument(where + "point host " + std::to_string(host) +
                                  " out of range or without an image");
    }
  }
  for (size_t n = 0; n < data.observations.size(); ++n) {
    const PhotometricObservation& obs = data.observations[n];
    if (obs.point < 0 || obs.point >= static_cast<int64_t>(num_points) ||
        !has_image(obs.target)) {
      throw std::invalid_argument(
          where + "observation " + std::to_string(n) +
          ": point out of range or target frame out of range or without an "
          "image");
    }
  }
}

namespace {

// Throws unless `cluster` is one of the decomposition's.
void CheckClusterIndex(const Decomposition& decomposition, int cluster) {
  if (cluster < 0 ||
      cluster >= static_cast<int>(decomposition.clusters.size())) {
    throw std::invalid_argument("MakeClusterProblem: no cluster " +
                                std::to_string(cluster));
  }
}

// MakeClusterProblem with the cluster's scope given, without the
// observations.
ClusterProblem ClusterProblemWithoutObservations(
    const PhotometricProblemData& problem, const Decomposition& decomposition,
    ClusterScope scope_of_cluster) {
  if (problem.frames.size() != decomposition.copies_of_frame.size() ||
      problem.inv_dist.size() != decomposition.owner_of_point.size() ||
      (!problem.patches.empty() &&
       problem.patches.size() != problem.inv_dist.size()) ||
      (!problem.host_pixels.empty() &&
       problem.host_pixels.size() != problem.inv_dist.size()) ||
      problem.observations.size() !=
          decomposition.copies_of_observation.size()) {
    throw std::invalid_argument(
        "MakeClusterProblem: the problem is not the "
        "one that was decomposed");
  }
  ClusterProblem cluster_problem;
  cluster_problem.scope = std::move(scope_of_cluster);
  const ClusterScope& scope = cluster_problem.scope;
  PhotometricProblemData& data = cluster_problem.data;
  data.camera = problem.camera;
  data.frames.reserve(scope.frames.size());
  for (size_t k = 0; k < scope.frames.size(); ++k) {
    data.frames.push_back(problem.frames[scope.frames[k]]);
    if (scope.frame_is_shared[k]) {
      FramePenalty penalty;
      penalty.frame = static_cast<int64_t>(k);
      penalty.global = problem.frames[scope.frames[k]];
      data.penalties.push_back(penalty);
    }
  }
  data.point_hosts.reserve(scope.points.size());
  data.inv_dist.reserve(scope.points.size());
  for (int64_t q : scope.points) {
    data.point_hosts.push_back(
        LocalIndex(scope.frames, problem.point_hosts[q]));
    data.inv_dist.push_back(problem.inv_dist[q]);
    if (!problem.patches.empty()) data.patches.push_back(problem.patches[q]);
    if (!problem.host_pixels.empty()) {
      data.host_pixels.push_back(problem.host_pixels[q]);
    }
  }
  return cluster_problem;
}

}  // namespace

ClusterProblem MakeClusterProblem(const PhotometricProblemData& problem,
                                  const Decomposition& decomposition,
                                  int cluster) {
  CheckClusterIndex(decomposition, cluster);
  ClusterProblem cluster_problem = ClusterProblemWithoutObservations(
      problem, decomposition, decomposition.clusters[cluster]);
  cluster_problem.data.observations =
      ClusterObservations(problem, cluster_problem.scope, 0,
                          cluster_problem.scope.observations.size());
  return cluster_problem;
}

ClusterProblem TakeClusterProblemWithoutObservations(
    const PhotometricProblemData& problem, Decomposition* decomposition,
    int cluster) {
  CheckClusterIndex(*decomposition, cluster);
  ClusterProblem cluster_problem = ClusterProblemWithoutObservations(
      problem, *decomposition, std::move(decomposition->clusters[cluster]));
  decomposition->clusters[cluster] = ClusterScope();
  return cluster_problem;
}

std::vector<PhotometricObservation> ClusterObservations(
    const PhotometricProblemData& problem, const ClusterScope& scope,
    size_t begin, size_t end) {
  if (begin > end || end > scope.observations.size() ||
      scope.weights.size() != scope.observations.size()) {
    throw std::invalid_argument("ClusterObservations: observations [" +
                                std::to_string(begin) + ", " +
                                std::to_string(end) + ") of a cluster of " +
                                std::to_string(scope.observations.size()));
  }
  std::vector<PhotometricObservation> observations;
  observations.reserve(end - begin);
  for (size_t k = begin; k < end; ++k) {
    const PhotometricObservation& obs =
        problem.observations.at(scope.observations[k]);
    observations.push_back({LocalIndex(scope.frames, obs.host),
                            LocalIndex(scope.points, obs.point),
                            LocalIndex(scope.frames, obs.target),
                            obs.weight * scope.weights[k]});
  }
  return observations;
}

std::vector<const Image*> ClusterImages(const ClusterScope& scope,
                                        const std::vector<Image>& images) {
  std::vector<const Image*> local_images(scope.frames.size(), nullptr);
  for (size_t k = 0; k < scope.frames.size(); ++k) {
    if (!scope.frame_needs_image[k]) continue;
    if (scope.frames[k] >= static_cast<int64_t>(images.size())) {
      throw std::invalid_argument("ClusterImages: no image for frame index " +
                                  std::to_string(scope.frames[k]));
    }
    local_images[k] = &images[scope.frames[k]];
  }
  return local_images;
}

}  // namespace dpba
