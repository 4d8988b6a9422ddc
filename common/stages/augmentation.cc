#include "common/stages/augmentation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <thread>

#include "common/map/observation_graph.h"
#include "common/util/options.h"

namespace dpba {
namespace {

int64_t FrameIndexOrThrow(const Map& map, FrameId id, const char* what) {
  const int64_t index = map.FrameIndex(id);
  if (index < 0) {
    throw std::invalid_argument(std::string("augmentation: ") + what +
                                " names unknown frame " + std::to_string(id));
  }
  return index;
}

// Candidate pairs (first < second) of frame indices, sorted and unique.
std::vector<std::pair<int64_t, int64_t>> CandidatePairIndices(
    const Map& map, const ObservationGraph& graph) {
  std::vector<std::pair<int64_t, int64_t>> pairs;
  for (const LoopEdge& loop : map.loops) {
    const int64_t a = FrameIndexOrThrow(map, loop.a, "a loop edge");
    const int64_t b = FrameIndexOrThrow(map, loop.b, "a loop edge");
    // Keyframe a with b and b's neighbours, and b with a and a's.
    const auto add_pairs = [&](int64_t keyframe, int64_t partner) {
      const auto add = [&](int64_t j) {
        if (j != keyframe && !graph.Adjacent(keyframe, j)) {
          pairs.emplace_back(std::min(keyframe, j), std::max(keyframe, j));
        }
      };
      for (const ObservationGraphEdge& edge : graph.edges(partner)) {
        add(edge.neighbor);
      }
      add(partner);
    };
    add_pairs(a, b);
    add_pairs(b, a);
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  return pairs;
}

}  // namespace

bool AugmentationOptions::Check(std::string* why) const {
  return CheckField(std::isfinite(margin_px) && margin_px >= 0.0, "margin_px",
                    "a finite number of pixels >= 0", margin_px, why) &&
         CheckField(min_relative_scale > 0.0 && min_relative_scale < 1.0,
                    "min_relative_scale", "in (0, 1)", min_relative_scale,
                    why) &&
         CheckField(
             std::isfinite(max_relative_scale) && max_relative_scale > 1.0,
             "max_relative_scale", "a finite number > 1", max_relative_scale,
             why) &&
         CheckField(num_threads >= 1, "num_threads", "> 0", num_threads, why);
}

std::vector<std::pair<FrameId, FrameId>> AugmentationCandidatePairs(
    const Map& map) {
  std::vector<std::pair<FrameId, FrameId>> pairs;
  for (const auto& [i, j] : CandidatePairIndices(map, ObservationGraph(map))) {
    const FrameId id_i = map.frames[i].id;
    const FrameId id_j = map.frames[j].id;
    pairs.emplace_back(std::min(id_i, id_j), std::max(id_i, id_j));
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

AugmentationResult AugmentMap(const AugmentationOptions& options, Map* map) {
  const auto start = std::chrono::steady_clock::now();
  std::string why;
  if (!options.Check(&why)) {
    throw std::invalid_argument("AugmentationOptions: " + why);
  }
  AugmentationResult result;
  result.num_observations_before =
      static_cast<int64_t>(map->observations.size());
  const auto finish = [&]() {
    result.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
    return result;
  };
  if (!options.enabled) return finish();

  const ObservationGraph graph(*map);
  const std::vector<std::pair<int64_t, int64_t>> pairs =
      CandidatePairIndices(*map, graph);
  result.num_candidate_pairs = static_cast<int64_t>(pairs.size());

  // Hosted points (and their coordinates in the host camera) of the frames
  // in some candidate pair. A pixel that cannot be unprojected is left out.
  const size_t num_frames = map->frames.size();
  std::vector<char> in_pair(num_frames, 0);
  for (const auto& [i, j] : pairs) in_pair[i] = in_pair[j] = 1;
  std::vector<std::vector<int64_t>> hosted(num_frames);
  std::vector<Vec3> point_host(map->points.size());
  for (size_t q = 0; q < map->points.size(); ++q) {
    const int64_t host = graph.host(q);
    if (!in_pair[host]) continue;
    const Point& point = map->points[q];
    Vec3 bearing_host;
    if (!map->camera.Unproject(point.uv_host, &bearing_host)) continue;
    point_host[q] = bearing_host / point.inv_dist_host;
    hosted[host].push_back(static_cast<int64_t>(q));
  }

  // Appends (point, target) indices of the new observations to `out`.
  const auto reproject = [&](int64_t host, int64_t target,
                             std::vector<std::pair<int64_t, int64_t>>* out) {
    const SE3 target_from_host = map->frames[target].cam_from_world *
                                 map->frames[host].cam_from_world.Inverse();
    const Mat3 R_target_host = target_from_host.RotationMatrix();
    const Vec3& t_target_host = target_from_host.translation;
    for (int64_t q : hosted[host]) {
      const Vec3 point_target = R_target_host * point_host[q] + t_target_host;
      // Distance in host over distance in target; 1/inv_dist = ||point_host||.
      const double relative_scale =
          1.0 / (map->points[q].inv_dist_host * point_target.norm());
      if (!(relative_scale > options.min_relative_scale &&
            relative_scale < options.max_relative_scale)) {
        continue;
      }
      Vec2 uv_target;
      if (!map->camera.Project(point_target, &uv_target) ||
          !map->camera.IsInImage(uv_target, options.margin_px) ||
          graph.HasObservation(q, target)) {
        continue;
      }
      out->emplace_back(q, target);
    }
  };
  // Thread k takes the pairs k, k + num_threads, ...; the final sort makes
  // the result independent of the split. A point hosted in i meets target j
  // only through the pair {i, j}, so the added observations are distinct.
  const size_t num_threads = std::min(static_cast<size_t>(options.num_threads),
                                      std::max<size_t>(pairs.size(), 1));
  std::vector<std::vector<std::pair<int64_t, int64_t>>> added(num_threads);
  const auto run = [&](size_t thread) {
    for (size_t k = thread; k < pairs.size(); k += num_threads) {
      reproject(pairs[k].first, pairs[k].second, &added[thread]);
      reproject(pairs[k].second, pairs[k].first, &added[thread]);
    }
  };
  std::vector<std::thread> workers;
  for (size_t thread = 1; thread < num_threads; ++thread) {
    workers.emplace_back(run, thread);
  }
  run(0);
  for (std::thread& worker : workers) worker.join();

  size_t num_added = 0;
  for (const auto& list : added) num_added += list.size();
  std::vector<Observation> observations;
  observations.reserve(num_added);
  for (const auto& list : added) {
    for (const auto& [q, target] : list) {
      observations.push_back({map->points[q].id, map->frames[target].id});
    }
  }
  std::sort(observations.begin(), observations.end(),
            [](const Observation& x, const Observation& y) {
              return x.point != y.point ? x.point < y.point
                                        : x.target < y.target;
            });
  map->observations.insert(map->observations.end(), observations.begin(),
                           observations.end());
  result.num_added = static_cast<int64_t>(observations.size());
  if (result.num_observations_before > 0) {
    result.added_fraction = static_cast<double>(result.num_added) /
                            static_cast<double>(result.num_observations_before);
  }
  return finish();
}

}  // namespace dpba
