#include "common/stages/pba.h"

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <utility>
#include <vector>

#include <spdlog/spdlog.h>

#include "common/util/options.h"

namespace dpba {
namespace {

// One progress line per LM iteration: i/max, the relative cost change, the
// iteration's time, and an upper bound on the time left (every remaining
// iteration at the mean time so far; LM usually stops earlier).
class IterationProgress {
 public:
  explicit IterationProgress(int max_iterations)
      : max_iterations_(max_iterations) {}

  void Log(const PhotometricIterationRecord& record) {
    if (record.iteration == 0) {
      spdlog::info(
          "pba iteration 0/{}: cost {:.6e}; preprocessing and first "
          "evaluation took {:.2f} s",
          max_iterations_, record.cost, record.time_seconds);
      start_time_ = record.time_seconds;
    } else {
      const double seconds = record.time_seconds - previous_time_;
      const double mean =
          (record.time_seconds - start_time_) / record.iteration;
      const double change =
          previous_cost_ > 0.0 ? (record.cost - previous_cost_) / previous_cost_
                               : 0.0;
      spdlog::info(
          "pba iteration {}/{}: cost {:.6e} ({:+.3e} relative), {}, "
          "radius {:.3e}, {:.2f} s, at most {:.0f} s left",
          record.iteration, max_iterations_, record.cost, change,
          record.successful ? "accepted" : "rejected",
          record.trust_region_radius, seconds,
          mean * (max_iterations_ - record.iteration));
    }
    previous_time_ = record.time_seconds;
    previous_cost_ = record.cost;
  }

 private:
  const int max_iterations_;
  double start_time_ = 0.0;
  double previous_time_ = 0.0;
  double previous_cost_ = 0.0;
};

}  // namespace

bool PyramidOptions::Check(std::string* why) const {
  return CheckField(levels >= 1, "levels", ">= 1", levels, why) &&
         CheckField(coarse_max_iterations >= 1, "coarse_max_iterations", ">= 1",
                    coarse_max_iterations, why) &&
         CheckField(reassociation_threshold >= 0.0, "reassociation_threshold",
                    ">= 0", reassociation_threshold, why);
}

bool PbaOptions::Check(std::string* why) const {
  return pyramid.Check(why) &&
         CheckField(max_iterations >= 1, "max_iterations", ">= 1",
                    max_iterations, why) &&
         CheckField(function_tolerance >= 0.0, "function_tolerance", ">= 0",
                    function_tolerance, why) &&
         CheckField(gradient_tolerance >= 0.0, "gradient_tolerance", ">= 0",
                    gradient_tolerance, why) &&
         CheckField(parameter_tolerance >= 0.0, "parameter_tolerance", ">= 0",
                    parameter_tolerance, why) &&
         CheckField(initial_trust_region_radius > 0.0,
                    "initial_trust_region_radius", "> 0",
                    initial_trust_region_radius, why) &&
         lm.Check(why);
}

namespace {

// One level of RunPba: `map` and `images` at that level's resolution.
PbaResult SolveLevel(const PbaOptions& options,
                     const PhotometricOptions& photometric_options,
                     const std::vector<Image>& images, Map* map,
                     const PbaIterationCallback& on_iteration) {
  map->RebuildIndex();
  PhotometricProblemData data = MakeCentralProblemData(*map, images);

  PbaResult result;
  result.num_frames = static_cast<int64_t>(data.frames.size());
  result.num_points = static_cast<int64_t>(data.inv_dist.size());
  result.num_observations = static_cast<int64_t>(data.observations.size());
  PhotometricProblem problem(std::move(data), ImagePointers(images),
                             photometric_options, options.lm.min_inv_dist,
                             options.lm.solver);

  PhotometricSolveOptions solve_options;
  solve_options.max_iterations = options.max_iterations;
  solve_options.initial_trust_region_radius =
      options.initial_trust_region_radius;
  solve_options.function_tolerance = options.function_tolerance;
  solve_options.gradient_tolerance = options.gradient_tolerance;
  solve_options.parameter_tolerance = options.parameter_tolerance;
  solve_options.linear_system = options.lm.linear_system;

  result.num_inv_dist_raised = problem.num_inv_dist_raised();
  result.structure_seconds = problem.structure_seconds();
  if (result.num_inv_dist_raised > 0) {
    spdlog::warn(
        "pba: {} inverse distance(s) below min_inv_dist {} raised "
        "to it",
        result.num_inv_dist_raised, options.lm.min_inv_dist);
  }
  if (options.lm.solver == PhotometricSolver::kNative) {
    spdlog::info(
        "pba: {} frames, {} points, {} observations; native solver, "
        "structure built in {:.2f} s",
        result.num_frames, result.num_points, result.num_observations,
        problem.structure_seconds());
  } else {
    spdlog::info(
        "pba: {} frames, {} points, {} observations; Ceres builds its "
        "problem structure",
        result.num_frames, result.num_points, result.num_observations);
  }
  IterationProgress progress(options.max_iterations);
  result.summary =
      problem.Solve(solve_options, [&](const PhotometricIterationRecord& record,
                                       const PhotometricProblem& current) {
        progress.Log(record);
        if (on_iteration) on_iteration(record, current);
      });
  const PhotometricSolveSummary& summary = result.summary;
  spdlog::info(
      "pba: cost {:.6e} -> {:.6e} in {} iterations ({} successful), "
      "{:.2f} s: {} ({})",
      summary.initial_photometric_cost, summary.final_photometric_cost,
      summary.num_iterations, summary.num_successful_iterations,
      summary.total_seconds,
      ceres::TerminationTypeToString(summary.termination_type),
      summary.message);
  if (!summary.IsSolutionUsable()) return result;

  for (size_t i = 0; i < map->frames.size(); ++i) {
    SetFrameState(problem.frames()[i], &map->frames[i]);
  }
  for (size_t q = 0; q < map->points.size(); ++q) {
    map->points[q].inv_dist_host = problem.inv_dist()[q];
  }
  return result;
}

// The re-association of PyramidOptions: drops from `map` the observations
// whose valid pattern pixels, at its state and at full resolution, cost
// more than ρ(threshold) each on average; returns how many.
int64_t DropDisagreeingObservations(
    double threshold, const PhotometricOptions& photometric_options,
    const std::vector<Image>& images, Map* map) {
  map->RebuildIndex();
  const PhotometricProblemData data = MakeCentralProblemData(*map, images);
  const std::vector<const Image*> image_pointers = ImagePointers(images);
  const double max_pixel_cost =
      RobustNorm(threshold, photometric_options.huber_gamma,
                 photometric_options.outlier_threshold);
  // dropped[q]: the target frames of point q's dropped observations.
  std::vector<std::vector<int64_t>> dropped(map->points.size());
  std::vector<PhotometricObservation> one(1);
  for (const PhotometricObservation& observation : data.observations) {
    one[0] = observation;
    const PhotometricCostSummary cost = EvaluatePhotometricCost(
        data.camera, image_pointers, data.frames, data.patches, data.inv_dist,
        one, photometric_options);
    if (cost.cost > static_cast<double>(cost.num_valid) * max_pixel_cost) {
      dropped[observation.point].push_back(observation.target);
    }
  }
  const size_t before = map->observations.size();
  std::vector<Observation>& observations = map->observations;
  observations.erase(
      std::remove_if(observations.begin(), observations.end(),
                     [&](const Observation& observation) {
                       const std::vector<int64_t>& targets =
                           dropped[map->PointIndex(observation.point)];
                       return std::find(targets.begin(), targets.end(),
                                        map->FrameIndex(observation.target)) !=
                              targets.end();
                     }),
      observations.end());
  return static_cast<int64_t>(before - map->observations.size());
}

}  // namespace

PbaResult RunPba(const PbaOptions& options,
                 const PhotometricOptions& photometric_options,
                 const std::vector<Image>& images, Map* map,
                 const PbaIterationCallback& on_iteration) {
  std::string why;
  if (!options.Check(&why)) throw std::invalid_argument("PbaOptions: " + why);
  const double reassociation_threshold =
      options.pyramid.reassociation_threshold;
  const double outlier_threshold = photometric_options.outlier_threshold;
  if (!CheckFields(
          outlier_threshold == 0.0 ||
              reassociation_threshold < outlier_threshold,
          {{"pyramid.reassociation_threshold", reassociation_threshold},
           {"photometric.outlier_threshold", outlier_threshold}},
          "reassociation_threshold < outlier_threshold when it is on", &why)) {
    throw std::invalid_argument("PbaOptions: " + why);
  }
  map->camera.AtLevel(options.pyramid.levels - 1);  // throws when too small
  std::vector<PbaLevelResult> coarse_levels;
  if (options.pyramid.levels > 1) {
    // pyramid[l - 1]: the images at level l.
    std::vector<std::vector<Image>> pyramid(options.pyramid.levels - 1);
    for (int l = 1; l < options.pyramid.levels; ++l) {
      pyramid[l - 1] = HalfResolution(l == 1 ? images : pyramid[l - 2]);
    }
    PbaOptions level_options = options;
    level_options.max_iterations = options.pyramid.coarse_max_iterations;
    for (int l = options.pyramid.levels - 1; l >= 1; --l) {
      Map level_map = *map;
      level_map.camera = map->camera.AtLevel(l);
      for (Point& point : level_map.points) {
        point.uv_host = Camera::PixelAtLevel(point.uv_host, l);
      }
      spdlog::info("pba: pyramid level {} of {}: {}x{} images", l,
                   options.pyramid.levels - 1, level_map.camera.width(),
                   level_map.camera.height());
      PbaLevelResult level{l, SolveLevel(level_options, photometric_options,
                                         pyramid[l - 1], &level_map, {})
                                  .summary};
      // SolveLevel left level_map's state as it was when the level found
      // no usable solution; only the state differs from *map.
      map->frames = level_map.frames;
      for (size_t q = 0; q < map->points.size(); ++q) {
        map->points[q].inv_dist_host = level_map.points[q].inv_dist_host;
      }
      coarse_levels.push_back(std::move(level));
    }
    spdlog::info("pba: pyramid level 0: {}x{} images", map->camera.width(),
                 map->camera.height());
  }
  int64_t num_dropped = 0;
  if (reassociation_threshold > 0.0) {
    num_dropped = DropDisagreeingObservations(reassociation_threshold,
                                              photometric_options, images, map);
    spdlog::info(
        "pba: re-association dropped {} of {} observations (pattern pixels "
        "costing more than a residual of {} grey levels on average)",
        num_dropped, map->observations.size() + num_dropped,
        reassociation_threshold);
  }
  PbaResult result =
      SolveLevel(options, photometric_options, images, map, on_iteration);
  result.coarse_levels = std::move(coarse_levels);
  result.num_observations_dropped = num_dropped;
  return result;
}

}  // namespace dpba
