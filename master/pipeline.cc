#include "master/pipeline.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include <spdlog/spdlog.h>

#include "common/geometry/image.h"
#include "common/map/map_io.h"
#include "common/map/map_spill.h"
#include "common/map/observation_graph.h"
#include "common/map/trajectory.h"
#include "common/partition/clustering.h"
#include "common/partition/decomposition.h"
#include "common/photometric/map_problem.h"
#include "common/stages/augmentation.h"
#include "common/stages/pba.h"
#include "common/stages/pgo.h"
#include "common/util/file_util.h"
#include "common/util/memory.h"
#include "common/util/timer.h"
#include "master/checkpoint.h"
#include "master/dpba.h"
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

// Where a run's files go and what it reads.
struct Context {
  const RunConfig& config;
  const std::string& output_dir;
  std::string Path(const std::string& name) const {
    return output_dir + "/" + name;
  }
};

// Writes trajectory_<name>.tum and evaluates it.
void FinishStage(const Context& run, const Map& map, StageReport* stage) {
  const std::vector<TimedPose> trajectory = FrameTrajectory(map);
  WriteTum(run.Path("trajectory_" + stage->name + ".tum"), trajectory);
  stage->ate = StageAte(map, trajectory, run.config.evaluation);
  if (stage->ate) {
    spdlog::info("{} ATE rmse {:.6f} m", stage->name, stage->ate->rmse);
  }
}

// A stage the map has had already, or nullopt.
std::optional<StageReport> SkipIfApplied(const Map& map,
                                         const std::string& name) {
  if (!WasApplied(map, name)) return std::nullopt;
  StageReport stage{name};
  stage.ran = false;
  stage.skipped_reason =
      "already applied to this map (its " + std::string(kProvenanceFile) + ")";
  spdlog::warn("{} skipped: {}", name, stage.skipped_reason);
  return stage;
}

// Records `stage` as failed in `report` and ends the run.
[[noreturn]] void Fail(StageReport stage, const std::string& message,
                       RunReport* report) {
  stage.failed = true;
  stage.message = message;
  const std::string name = stage.name;
  report->stages.push_back(std::move(stage));
  throw StageFailure(name, message);
}

StageReport RunPgoStage(const Context& run, Map* map, RunReport* report) {
  if (auto skipped = SkipIfApplied(*map, "pgo")) return *skipped;
  StageReport stage{"pgo"};
  const auto start = Clock::now();
  const PgoResult result = RunPoseGraphOptimization(run.config.pgo, map);
  stage.time_s = SecondsSince(start);
  stage.termination = result.termination;
  if (result.failed) {
    Fail(stage, "Ceres found no usable solution: " + result.solver_message,
         report);
  }
  if (!result.ran) {
    stage.ran = false;
    stage.skipped_reason = result.skipped_reason;
    spdlog::info("pgo skipped: {}", result.skipped_reason);
    return stage;
  }
  stage.message = result.solver_message;
  stage.figures = {{"odometry_edges", result.num_odometry_edges},
                   {"loop_edges", result.num_loop_edges},
                   {"iterations", result.iterations},
                   {"initial_sum_of_squares", result.initial_sum_of_squares},
                   {"final_sum_of_squares", result.final_sum_of_squares}};
  spdlog::info(
      "pgo: {} odometry and {} loop edges, sum of squares {:.6g} -> "
      "{:.6g}",
      result.num_odometry_edges, result.num_loop_edges,
      result.initial_sum_of_squares, result.final_sum_of_squares);
  map->applied_stages.push_back("pgo");
  FinishStage(run, *map, &stage);
  return stage;
}

StageReport RunAugmentationStage(const RunConfig& config, Map* map) {
  if (auto skipped = SkipIfApplied(*map, "augment")) return *skipped;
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
  map->applied_stages.push_back("augment");
  return stage;
}

// The host-frame partition and its decomposition (eq. 4-6) with the map's
// problem data it was made of, which dpba takes over, and the map's points
// and observations in their spill file until dpba's finish; the owner
// cluster of each point stays, for the colours of points.ply.
struct Partition {
  PhotometricProblemData data;  // MakeMapProblemData, without host patches
  Decomposition decomposition;
  std::unique_ptr<SpilledMapStructure> spilled;
  std::vector<int> owner_of_point;
};

// Partitions the host frames for num_workers workers and reports the sizes
// of the cluster problems (suppl. A, Table 6); writes clusters.csv. For dpba
// the map's points and observations then wait in a spill file: from here to
// dpba's finish the master needs the map's frames only (docs/design.md
// "Master memory"); otherwise only the owners of the points are kept.
Partition RunClusteringStage(const Context& run, int num_workers, bool for_dpba,
                             Map* map, StageReport* stage) {
  // The observation graph is made once, and gone before the decomposition;
  // for dpba the map's points and observations are spilled before the
  // problem structure is made from it.
  ClusteringResult clustering;
  Partition partition;
  const size_t num_points = map->points.size();
  const size_t num_observations = map->observations.size();
  {
    const ObservationGraph graph(*map);
    clustering = ClusterFrames(*map, graph, run.config.clustering, num_workers);
    partition.data = MakeMapProblemVariables(*map);
    if (for_dpba) {
      partition.spilled = std::make_unique<SpilledMapStructure>(
          map, run.Path("points_and_observations"));
      spdlog::info(
          "cluster: the map's points and observations wait in {} ({:.1f} MB) "
          "until dpba's finish",
          partition.spilled->path(), partition.spilled->bytes() / 1e6);
    }
    SetProblemStructure(MakeProblemStructure(graph), &partition.data);
  }
  partition.decomposition = Decompose(
      partition.data, clustering.cluster_of_frame, clustering.num_clusters,
      run.config.clustering.max_copies_per_camera,
      run.config.clustering.residuals);
  const Decomposition& decomposition = partition.decomposition;
  stage->time_s = clustering.seconds;

  std::string csv = "frame,cluster\n";
  for (size_t i = 0; i < map->frames.size(); ++i) {
    csv += std::to_string(map->frames[i].id) + "," +
           std::to_string(clustering.cluster_of_frame[i]) + "\n";
  }
  WriteFileAtomic(run.Path("clusters.csv"), csv);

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
      frames / static_cast<double>(map->frames.size());
  stage->figures = {
      {"clusters", num_clusters},
      {"min_host_frames", *min_size},
      {"max_host_frames", *max_size},
      {"balanced", clustering.balanced ? 1.0 : 0.0},
      {"fusions", static_cast<double>(clustering.fusions.size())},
      {"cameras_per_cluster", fraction(frames, map->frames.size())},
      {"landmarks_per_cluster", fraction(points, num_points)},
      {"observations_per_cluster", fraction(observations, num_observations)},
      {"copies_per_camera", copies_per_camera},
      {"dropped_observations",
       static_cast<double>(decomposition.num_dropped_observations)}};
  spdlog::info(
      "cluster ({}): {} clusters of {}..{} host frames, {:.2f} copies per "
      "camera, {} fusion(s), {} observation(s) in no cluster",
      ToString(clustering.strategy), num_clusters, *min_size, *max_size,
      copies_per_camera, clustering.fusions.size(),
      decomposition.num_dropped_observations);
  if (copies_per_camera > 2.0 &&
      run.config.clustering.max_copies_per_camera == 0.0) {
    spdlog::warn(
        "cluster: {:.2f} copies per camera: the workers hold most of the map "
        "each; clustering.max_copies_per_camera bounds the copies "
        "(docs/design.md \"The copies bound\")",
        copies_per_camera);
  }
  partition.owner_of_point = decomposition.owner_of_point;
  if (!for_dpba) {
    partition.data = PhotometricProblemData();
    partition.decomposition = Decomposition();
  }
  return partition;
}

// The grey level at each point's host pixel, for points.ply.
std::vector<double> HostIntensities(const Map& map,
                                    const std::vector<Image>& images) {
  std::vector<double> intensity(map.points.size());
  for (size_t q = 0; q < map.points.size(); ++q) {
    const Point& point = map.points[q];
    intensity[q] = images[map.FrameIndex(point.host)].InterpolateIntensity(
        point.uv_host.x(), point.uv_host.y(), ImageInterpolation::kBilinear);
  }
  return intensity;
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

// Returns the grey level at each point's host pixel.
std::vector<double> RunPbaStage(const Context& run, Map* map,
                                ConvergenceLog* convergence,
                                RunReport* report) {
  StageReport stage{"pba"};
  const auto start = Clock::now();
  const std::vector<Image> images = LoadFrameImages(*map);
  const auto on_iteration = [&](const PhotometricIterationRecord& record,
                                const PhotometricProblem& problem) {
    ConvergenceLog::Row row;
    row.stage = "pba";
    row.iteration = record.iteration;
    row.wall_time_s = record.time_seconds;
    row.global_cost = row.local_cost = record.cost;
    row.cpu_time_s = record.cpu_seconds;
    if (const auto ate = StageAte(*map, StateTrajectory(*map, problem),
                                  run.config.evaluation)) {
      row.ate = ate->rmse;
    }
    convergence->Add(row);
  };
  const PbaResult result =
      RunPba(run.config.pba, run.config.photometric, images, map, on_iteration);
  stage.time_s = SecondsSince(start);
  const PhotometricSolveSummary& s = result.summary;
  stage.termination = ceres::TerminationTypeToString(s.termination_type);
  if (!s.IsSolutionUsable()) {
    Fail(stage,
         "the " + ToString(run.config.pba.lm.solver) +
             " solver found no usable solution: " + s.message,
         report);
  }
  stage.message = s.message;
  const double per_iteration =
      s.num_iterations > 0 ? s.total_seconds / s.num_iterations : 0.0;
  // One LM iteration's CPU time, the preprocessing and the initial
  // evaluation (before iteration 1's record) left out.
  const double cpu_per_iteration =
      s.iterations.size() > 1
          ? (s.iterations.back().cpu_seconds - s.iterations[0].cpu_seconds) /
                s.iterations.back().iteration
          : 0.0;
  stage.figures = {
      {"initial_cost", s.initial_photometric_cost},
      {"final_cost", s.final_photometric_cost},
      {"iterations", s.num_iterations},
      {"successful_iterations", s.num_successful_iterations},
      {"time_per_iteration_s", per_iteration},
      {"cpu_s_per_iteration", cpu_per_iteration},
      {"evaluation_s", s.evaluation_seconds},
      {"jacobian_evaluation_s", s.jacobian_evaluation_seconds},
      {"linear_solver_s", s.linear_solver_seconds},
      {"schur_s", s.schur_seconds},
      {"factorization_s", s.factorization_seconds},
      {"back_substitution_s", s.back_substitution_seconds},
      {"preprocessor_s", s.preprocessor_seconds},
      {"structure_s", result.structure_seconds},
      {"out_of_image_pixels", static_cast<double>(s.num_out_of_image)},
      {"behind_camera_pixels", static_cast<double>(s.num_behind_camera)},
      {"inv_dist_raised_to_bound",
       static_cast<double>(result.num_inv_dist_raised)}};
  // The coarser pyramid levels' solves (pba.pyramid), coarsest first.
  for (const PbaLevelResult& level : result.coarse_levels) {
    const PhotometricSolveSummary& ls = level.summary;
    const std::string prefix = "level" + std::to_string(level.level) + "_";
    stage.figures.push_back({prefix + "iterations", ls.num_iterations});
    stage.figures.push_back({prefix + "final_cost", ls.final_photometric_cost});
    stage.figures.push_back(
        {prefix + "time_per_iteration_s",
         ls.num_iterations > 0 ? ls.total_seconds / ls.num_iterations : 0.0});
  }
  map->applied_stages.push_back("pba");
  FinishStage(run, *map, &stage);
  report->stages.push_back(std::move(stage));
  return HostIntensities(*map, images);
}

// Runs dpba; returns the grey level at each point's host pixel.
std::vector<double> RunDpbaStage(const Context& run, Partition* partition,
                                 Map* map, ConvergenceLog* convergence,
                                 proto::Communicator& comm,
                                 const DpbaCheckpoint* resume,
                                 RunReport* report) {
  StageReport stage{"dpba"};
  const auto start = Clock::now();
  double time_to_solution = 0.0;
  const auto on_iteration = [&](DpbaIterationRecord* record,
                                const Map& current) {
    ConvergenceLog::Row row;
    row.stage = "dpba";
    row.iteration = record->iteration;
    row.wall_time_s = record->time_seconds;
    row.global_cost = record->global_cost;
    row.local_cost = record->local_cost;
    row.rho = record->rho_rotation;
    time_to_solution +=
        record->slowest_local_cpu_seconds + record->consensus_seconds;
    row.cpu_time_s = time_to_solution;
    row.local_iterations = record->local_iterations;
    row.successful_local_steps = record->successful_local_steps;
    row.clusters_without_step = record->clusters_without_step;
    row.consensus_rotation = record->consensus_residual.rotation;
    row.consensus_translation_m = record->consensus_residual.translation;
    if (record->ate_rmse) {  // a record restored from a checkpoint
      row.ate = record->ate_rmse;
    } else if (const auto ate = StageAte(current, FrameTrajectory(current),
                                         run.config.evaluation)) {
      row.ate = record->ate_rmse = ate->rmse;
    }
    convergence->Add(row);
  };
  const std::string config_yaml = RunConfigToYaml(run.config);
  const auto on_checkpoint = [&](const DpbaCheckpoint& checkpoint) {
    WriteCheckpoint(run.Path(kCheckpointFile), config_yaml, checkpoint);
  };
  const DpbaResult result = RunDpba(
      run.config.dpba, run.config.photometric, std::move(partition->data),
      std::move(partition->decomposition), run.config.pba.pyramid.levels, map,
      comm, on_iteration, resume, on_checkpoint, partition->spilled.get());
  // A finished run needs no checkpoint among its outputs.
  std::filesystem::remove(run.Path(kCheckpointFile));
  stage.time_s = SecondsSince(start);
  double slowest_local = 0.0, consensus = 0.0, local_wall = 0.0,
         preprocessor = 0.0;
  for (const DpbaIterationRecord& record : result.iterations) {
    slowest_local += record.slowest_local_cpu_seconds;
    consensus += record.consensus_seconds;
    local_wall += record.local_wall_seconds;
    preprocessor += record.preprocessor_seconds;
  }
  const double n = static_cast<double>(result.iterations.size());
  stage.figures = {
      {"clusters", result.num_clusters},
      {"kappa", result.kappa},
      {"outer_iterations", n},
      {"initial_global_cost", result.initial_global_cost},
      {"final_global_cost", result.final_global_cost},
      {"final_local_cost", result.final_local_cost},
      {"slowest_local_update_cpu_s_per_iteration", slowest_local / n},
      {"consensus_s_per_iteration", consensus / n},
      {"ceres_preprocessor_share",
       local_wall > 0.0 ? preprocessor / local_wall : 0.0},
      {"scale_fallbacks", result.num_scale_fallbacks},
      {"degenerate_clusters", result.num_degenerate_clusters}};
  // The outer iterations on each coarser pyramid level (pba.pyramid) and
  // their mean wall time.
  for (int l = run.config.pba.pyramid.levels - 1; l >= 1; --l) {
    int count = 0;
    double seconds = 0.0;
    for (size_t k = 0; k < result.iterations.size(); ++k) {
      if (result.iterations[k].level != l) continue;
      ++count;
      seconds += result.iterations[k].time_seconds -
                 (k > 0 ? result.iterations[k - 1].time_seconds : 0.0);
    }
    const std::string prefix = "level" + std::to_string(l) + "_";
    stage.figures.push_back({prefix + "outer_iterations", count});
    stage.figures.push_back({prefix + "time_per_outer_iteration_s",
                             count > 0 ? seconds / count : 0.0});
  }
  for (const auto& [part, bytes] : result.peak_rss) {
    report->master_peak_rss.push_back({"dpba_" + part, bytes});
  }
  map->applied_stages.push_back("dpba");
  FinishStage(run, *map, &stage);
  report->stages.push_back(std::move(stage));
  return result.host_intensity;
}

// Runs one stage and records the master's peak RSS in it (at least that of
// the parts it recorded itself); any error in it ends the run as that
// stage's failure.
template <class Body>
auto RunStage(const std::string& name, RunReport* report, Body body) {
  try {
    ResetPeakRss();
    const size_t first_part = report->master_peak_rss.size();
    auto result = body();
    int64_t peak = PeakRssSinceResetBytes();
    for (size_t k = first_part; k < report->master_peak_rss.size(); ++k) {
      peak = std::max(peak, report->master_peak_rss[k].second);
    }
    report->master_peak_rss.push_back({name, peak});
    return result;
  } catch (const StageFailure&) {
    throw;
  } catch (const DpbaStopped&) {
    throw;
  } catch (const std::exception& e) {
    Fail(StageReport{name}, e.what(), report);
  }
}

}  // namespace

void RunPipeline(const RunConfig& config, const std::string& output_dir,
                 int num_workers, Map* map, RunReport* report,
                 proto::Communicator* comm, const DpbaCheckpoint* resume) {
  const Context run{config, output_dir};
  report->stages.push_back(RunStage("init", report, [&] {
    StageReport init{"init"};
    FinishStage(run, *map, &init);
    return init;
  }));
  report->stages.push_back(
      RunStage("pgo", report, [&] { return RunPgoStage(run, map, report); }));
  report->stages.push_back(RunStage(
      "augment", report, [&] { return RunAugmentationStage(config, map); }));
  const bool distributed = UsesDpba(config, num_workers);
  Partition partition;
  if (num_workers > 0) {
    report->stages.push_back(RunStage("cluster", report, [&] {
      StageReport cluster{"cluster"};
      partition =
          RunClusteringStage(run, num_workers, distributed, map, &cluster);
      return cluster;
    }));
  }
  const std::string solver = distributed ? "dpba" : "pba";
  const std::vector<double> intensity = RunStage(solver, report, [&] {
    ConvergenceLog convergence(run.Path("convergence.csv"));
    if (!distributed) {
      if (resume) throw std::invalid_argument("--resume: the solver is pba");
      return RunPbaStage(run, map, &convergence, report);
    }
    if (num_workers == 0 || comm == nullptr) {
      throw std::invalid_argument(
          "solver: dpba needs workers (mpirun -np 2 or more)");
    }
    return RunDpbaStage(run, &partition, map, &convergence, *comm, resume,
                        report);
  });

  const bool by_cluster = config.points_colour == PointsColour::kCluster &&
                          !partition.owner_of_point.empty();
  WritePointsPly(run.Path("points.ply"), *map,
                 by_cluster ? ClusterColours(partition.owner_of_point)
                            : GreyColours(intensity));
  WriteMap(*map, run.Path("map"));
}

}  // namespace dpba
