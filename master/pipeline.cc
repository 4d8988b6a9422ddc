#include "master/pipeline.h"

#include <chrono>

#include <spdlog/spdlog.h>

#include "common/augmentation.h"
#include "common/image.h"
#include "common/map_io.h"
#include "common/pba.h"
#include "common/pgo.h"
#include "common/trajectory.h"
#include "master/outputs.h"

namespace dpba {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

std::optional<AteResult> StageAte(const Map& map,
                                  const std::vector<TimedPose>& trajectory,
                                  const AteOptions& options) {
  if (map.groundtruth.empty()) return std::nullopt;
  return ComputeAte(map.groundtruth, trajectory, options);
}

// Writes trajectory_<name>.tum and evaluates it.
void FinishStage(const RunConfig& config, const Map& map, StageReport* stage) {
  const std::vector<TimedPose> trajectory = FrameTrajectory(map);
  WriteTum(config.output + "/trajectory_" + stage->name + ".tum", trajectory);
  stage->ate = StageAte(map, trajectory, config.evaluation);
  if (stage->ate) {
    spdlog::info("{} ATE rmse {:.6f} m", stage->name, stage->ate->rmse);
  }
}

StageReport RunPgoStage(const RunConfig& config, Map* map) {
  StageReport stage{"pgo"};
  const auto start = Clock::now();
  const PgoResult result = RunPoseGraphOptimization(config.pgo, map);
  stage.time_s = SecondsSince(start);
  if (!result.ran) {
    stage.ran = false;
    stage.skipped_reason = result.skipped_reason;
    spdlog::info("pgo skipped: {}", result.skipped_reason);
    return stage;
  }
  stage.figures = {{"odometry_edges", result.num_odometry_edges},
                   {"loop_edges", result.num_loop_edges},
                   {"iterations", result.iterations},
                   {"initial_cost", result.initial_cost},
                   {"final_cost", result.final_cost}};
  spdlog::info("pgo: {} odometry and {} loop edges, cost {:.6g} -> {:.6g}",
               result.num_odometry_edges, result.num_loop_edges,
               result.initial_cost, result.final_cost);
  FinishStage(config, *map, &stage);
  return stage;
}

StageReport RunAugmentationStage(const RunConfig& config, Map* map) {
  StageReport stage{"augment"};
  if (!config.augmentation.enabled) {
    stage.ran = false;
    stage.skipped_reason = "disabled by augmentation.enabled";
    return stage;
  }
  const AugmentationResult result = AugmentMap(config.augmentation, map);
  stage.time_s = result.seconds;
  stage.figures = {{"candidate_pairs", result.num_candidate_pairs},
                   {"observations_before", result.num_observations_before},
                   {"observations_added", result.num_added},
                   {"added_fraction", result.added_fraction}};
  spdlog::info("augment: {} candidate pairs, {} observations added ({:.1f}%)",
               result.num_candidate_pairs, result.num_added,
               100.0 * result.added_fraction);
  return stage;
}

std::vector<Image> LoadImages(const Map& map) {
  std::vector<Image> images;
  images.reserve(map.frames.size());
  for (const Frame& frame : map.frames) {
    images.push_back(LoadImage(map.directory + "/" + frame.image));
  }
  return images;
}

// The trajectory of a problem state (frames in map order).
std::vector<TimedPose> StateTrajectory(const Map& map,
                                       const PhotometricProblem& problem) {
  Map state;
  state.frames = map.frames;
  for (size_t i = 0; i < state.frames.size(); ++i) {
    SetFrameState(problem.frames()[i], &state.frames[i]);
  }
  return FrameTrajectory(state);
}

StageReport RunPbaStage(const RunConfig& config, Map* map,
                        ConvergenceLog* convergence) {
  StageReport stage{"pba"};
  const auto start = Clock::now();
  const std::vector<Image> images = LoadImages(*map);
  spdlog::info("pba: loaded {} images in {:.2f} s", images.size(),
               SecondsSince(start));
  const auto on_iteration = [&](const PhotometricIterationRecord& record,
                                const PhotometricProblem& problem) {
    ConvergenceLog::Row row;
    row.stage = "pba";
    row.iteration = record.iteration;
    row.wall_time_s = record.time_seconds;
    row.global_cost = row.local_cost = record.cost;
    if (const auto ate = StageAte(*map, StateTrajectory(*map, problem),
                                  config.evaluation)) {
      row.ate = ate->rmse;
    }
    convergence->Add(row);
  };
  const PbaResult result =
      RunPba(config.pba, config.photometric, images, map, on_iteration);
  stage.time_s = SecondsSince(start);
  const PhotometricSolveSummary& s = result.summary;
  const double per_iteration =
      s.num_iterations > 0 ? s.total_seconds / s.num_iterations : 0.0;
  stage.figures = {
      {"initial_cost", s.initial_photometric_cost},
      {"final_cost", s.final_photometric_cost},
      {"iterations", s.num_iterations},
      {"successful_iterations", s.num_successful_iterations},
      {"time_per_iteration_s", per_iteration},
      {"evaluation_s", s.evaluation_seconds},
      {"linear_solver_s", s.linear_solver_seconds},
      {"out_of_image_pixels", static_cast<double>(s.num_out_of_image)},
      {"behind_camera_pixels", static_cast<double>(s.num_behind_camera)}};
  spdlog::info("pba: {} ({} iterations, cost {:.6g} -> {:.6g})", s.message,
               s.num_iterations, s.initial_photometric_cost,
               s.final_photometric_cost);
  FinishStage(config, *map, &stage);
  return stage;
}

}  // namespace

void RunCentralPipeline(const RunConfig& config, Map* map, RunReport* report) {
  StageReport init{"init"};
  FinishStage(config, *map, &init);
  report->stages.push_back(init);

  report->stages.push_back(RunPgoStage(config, map));
  report->stages.push_back(RunAugmentationStage(config, map));
  ConvergenceLog convergence(config.output + "/convergence.csv");
  report->stages.push_back(RunPbaStage(config, map, &convergence));

  WritePointsPly(config.output + "/points.ply", *map, {});
  WriteMap(*map, config.output + "/map");
}

}  // namespace dpba
