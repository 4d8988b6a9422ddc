#include "master/pipeline.h"

#include <algorithm>
#include <chrono>

#include <spdlog/spdlog.h>

#include "common/stages/augmentation.h"
#include "common/partition/clustering.h"
#include "common/partition/decomposition.h"
#include "common/util/file_util.h"
#include "common/geometry/image.h"
#include "common/map/map_io.h"
#include "common/stages/pba.h"
#include "common/stages/pgo.h"
#include "common/util/timer.h"
#include "common/map/trajectory.h"
#include "master/outputs.h"

namespace dpba {
namespace {

using Clock = std::chrono::steady_clock;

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

// Partitions the host frames for num_workers workers and reports the sizes
// of the cluster problems (suppl. A, Table 6); writes clusters.csv. Returns
// the owner cluster of each point, for the colours of points.ply.
std::vector<int> RunClusteringStage(const RunConfig& config, int num_workers,
                                    const Map& map, StageReport* stage) {
  const ClusteringResult clustering =
      ClusterFrames(map, config.clustering, num_workers);
  const Decomposition decomposition =
      Decompose(MakeProblemStructure(ObservationGraph(map)), clustering.cluster_of_frame,
                clustering.num_clusters);
  stage->time_s = clustering.seconds;

  std::string csv = "frame,cluster\n";
  for (size_t i = 0; i < map.frames.size(); ++i) {
    csv += std::to_string(map.frames[i].id) + "," +
           std::to_string(clustering.cluster_of_frame[i]) + "\n";
  }
  WriteFileAtomic(config.output + "/clusters.csv", csv);

  const int num_clusters = clustering.num_clusters;
  double frames = 0.0, points = 0.0, observations = 0.0;
  for (const ClusterScope& scope : decomposition.clusters) {
    frames += static_cast<double>(scope.frames.size());
    points += static_cast<double>(scope.points.size());
    observations += static_cast<double>(scope.observations.size());
  }
  const auto fraction = [&](double total, size_t whole) {
    return whole == 0 ? 0.0 : total / num_clusters / static_cast<double>(whole);
  };
  const auto [min_size, max_size] = std::minmax_element(
      clustering.cluster_sizes.begin(), clustering.cluster_sizes.end());
  const double copies_per_camera =
      frames / static_cast<double>(map.frames.size());
  stage->figures = {
      {"clusters", num_clusters},
      {"min_host_frames", *min_size},
      {"max_host_frames", *max_size},
      {"balanced", clustering.balanced ? 1.0 : 0.0},
      {"fusions", static_cast<double>(clustering.fusions.size())},
      {"cameras_per_cluster", fraction(frames, map.frames.size())},
      {"landmarks_per_cluster", fraction(points, map.points.size())},
      {"observations_per_cluster",
       fraction(observations, map.observations.size())},
      {"copies_per_camera", copies_per_camera}};
  spdlog::info(
      "cluster ({}): {} clusters of {}..{} host frames, {:.2f} copies per "
      "camera, {} fusion(s)",
      ToString(clustering.strategy), num_clusters, *min_size, *max_size,
      copies_per_camera, clustering.fusions.size());
  return decomposition.owner_of_point;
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
      {"jacobian_evaluation_s", s.jacobian_evaluation_seconds},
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

void RunPipeline(const RunConfig& config, int num_workers, Map* map,
                 RunReport* report) {
  StageReport init{"init"};
  FinishStage(config, *map, &init);
  report->stages.push_back(init);

  report->stages.push_back(RunPgoStage(config, map));
  report->stages.push_back(RunAugmentationStage(config, map));
  std::vector<int> cluster_of_point;
  if (num_workers > 0) {
    StageReport cluster{"cluster"};
    cluster_of_point = RunClusteringStage(config, num_workers, *map, &cluster);
    report->stages.push_back(cluster);
  }
  ConvergenceLog convergence(config.output + "/convergence.csv");
  report->stages.push_back(RunPbaStage(config, map, &convergence));

  WritePointsPly(config.output + "/points.ply", *map, cluster_of_point);
  WriteMap(*map, config.output + "/map");
}

}  // namespace dpba
