#include "worker/local_solver.h"

#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "common/geometry/image.h"
#include "common/partition/consensus.h"
#include "common/partition/local_update.h"
#include "common/photometric/map_problem.h"
#include "common/util/memory.h"
#include "common/util/timer.h"

namespace dpba {
namespace {

constexpr int kMasterRank = 0;
// One level of a cluster's image pyramid (docs/design.md "Coarse to
// fine"): the camera there, the images of the local frames that a local
// residual targets (empty for the others) and, until the cluster moves to
// the level, the host patches made there.
struct ClusterLevel {
  Camera camera;
  std::vector<Image> images;
  std::vector<HostPatch> patches;
};

// One cluster's local problem and the images it reads.
struct LocalCluster {
  int cluster = 0;
  // Per level, 0 the full resolution; the problem holds pointers to the
  // images of `level`, and the finer levels wait to be moved to.
  std::vector<ClusterLevel> levels;
  int level = 0;
  // Grey level at the host pixel of each owned point at full resolution, in
  // the order of LocalUpdate::GetOwnedPoints.
  std::vector<float> owned_host_intensity;
  std::unique_ptr<LocalUpdate> update;
};

// Receives the observation chunks that follow `setup` into its
// problem.data.observations and its scope's observations and weights, until
// they hold the setup's num_observations. Throws CommError when the setup
// already carries any of them or a chunk is not the one due (another
// cluster, a gap or an overlap, an empty chunk, one beyond the count, lists
// of unequal sizes).
void ReceiveObservations(proto::Communicator& comm,
                         proto::ClusterSetup* setup) {
  ClusterScope& scope = setup->problem.scope;
  std::vector<PhotometricObservation>& observations =
      setup->problem.data.observations;
  const std::string setup_origin =
      proto::DescribeOrigin(kMasterRank, proto::Tag::kClusterSetup);
  const std::string origin =
      proto::DescribeOrigin(kMasterRank, proto::Tag::kObservationChunk);
  const std::string of_cluster = " of cluster " + std::to_string(scope.cluster);
  if (!observations.empty() || !scope.observations.empty() ||
      !scope.weights.empty()) {
    throw proto::CommError(setup_origin + ": the setup" + of_cluster +
                           " carries observations; they are due in "
                           "observation chunks");
  }
  // Each observation is one (point, target) pair of the scope.
  const int64_t total = setup->num_observations;
  if (total < 0 || static_cast<double>(total) >
                       static_cast<double>(scope.points.size()) *
                           static_cast<double>(scope.frames.size())) {
    throw proto::CommError(setup_origin + ": " + std::to_string(total) +
                           " observations announced" + of_cluster + " for " +
                           std::to_string(scope.points.size()) +
                           " points and " +
                           std::to_string(scope.frames.size()) + " frames");
  }
  observations.reserve(total);
  scope.observations.reserve(total);
  scope.weights.reserve(total);
  while (static_cast<int64_t>(observations.size()) < total) {
    proto::ObservationChunk chunk = comm.Recv<proto::ObservationChunk>(
        kMasterRank, proto::Tag::kObservationChunk);
    const size_t size = chunk.observations.size();
    if (chunk.cluster != scope.cluster ||
        chunk.first != static_cast<int64_t>(observations.size()) || size == 0 ||
        static_cast<int64_t>(size) > total - chunk.first ||
        chunk.indices.size() != size || chunk.weights.size() != size) {
      throw proto::CommError(
          origin + ": observations [" + std::to_string(chunk.first) + ", +" +
          std::to_string(size) + ") of cluster " +
          std::to_string(chunk.cluster) + " with " +
          std::to_string(chunk.indices.size()) + " indices and " +
          std::to_string(chunk.weights.size()) + " weights where " +
          std::to_string(observations.size()) + of_cluster + "'s " +
          std::to_string(total) + " were due next");
    }
    observations.insert(observations.end(), chunk.observations.begin(),
                        chunk.observations.end());
    scope.observations.insert(scope.observations.end(), chunk.indices.begin(),
                              chunk.indices.end());
    scope.weights.insert(scope.weights.end(), chunk.weights.begin(),
                         chunk.weights.end());
  }
}

// Receives the image files that follow the setup of `scope` (one per frame
// with frame_needs_image, in local order): the encoded bytes per local
// frame, empty for the others. Throws CommError when a file is not the one
// due.
std::vector<std::string> ReceiveImageFiles(proto::Communicator& comm,
                                           const ClusterScope& scope) {
  std::vector<std::string> files(scope.frame_needs_image.size());
  for (size_t k = 0; k < files.size(); ++k) {
    if (!scope.frame_needs_image[k]) continue;
    proto::ImageFile file =
        comm.Recv<proto::ImageFile>(kMasterRank, proto::Tag::kImageFile);
    if (file.cluster != scope.cluster ||
        file.frame != static_cast<int64_t>(k)) {
      throw proto::CommError(
          proto::DescribeOrigin(kMasterRank, proto::Tag::kImageFile) +
          ": the image of cluster " + std::to_string(file.cluster) +
          ", frame " + std::to_string(file.frame) + " where that of cluster " +
          std::to_string(scope.cluster) + ", frame " + std::to_string(k) +
          " was due");
    }
    files[k] = std::move(file.bytes);
  }
  return files;
}

// Decodes `image_files` (per local frame of `setup`, freed as they are
// decoded), builds `num_levels` levels of the pyramid from them with their
// host patches, and keeps only the images of target frames.
void BuildLevels(int num_levels, const proto::ClusterSetup& setup,
                 std::vector<std::string>* image_files, LocalCluster* local) {
  const ClusterScope& scope = setup.problem.scope;
  const PhotometricProblemData& data = setup.problem.data;
  const std::string where = "cluster " + std::to_string(local->cluster);
  if (image_files->size() != scope.frames.size()) {
    throw std::invalid_argument(
        where + ": " + std::to_string(image_files->size()) + " images for " +
        std::to_string(scope.frames.size()) + " frames");
  }
  local->levels.resize(num_levels);
  std::vector<Image>& full = local->levels[0].images;
  full.resize(scope.frames.size());
  for (size_t k = 0; k < scope.frames.size(); ++k) {
    if (!scope.frame_needs_image[k]) continue;
    const std::string& name = setup.image_names[k];
    full[k] = DecodeImage((*image_files)[k], name);
    (*image_files)[k] = std::string();
    const std::string mismatch =
        data.camera.ImageSizeMismatch(name, full[k].width(), full[k].height());
    if (!mismatch.empty()) throw std::invalid_argument(where + ": " + mismatch);
  }
  std::vector<bool> is_target(scope.frames.size(), false);
  for (const PhotometricObservation& obs : data.observations) {
    is_target[obs.target] = true;
  }
  std::vector<Eigen::Vector2d> host_pixels = data.host_pixels;
  for (int l = 0; l < num_levels; ++l) {
    ClusterLevel& level = local->levels[l];
    if (l > 0) {
      level.images = HalfResolution(local->levels[l - 1].images);
      for (Eigen::Vector2d& uv : host_pixels) uv = Camera::PixelAtLevel(uv, 1);
    }
    level.camera = data.camera.AtLevel(l);
    level.patches = MakeHostPatches(level.camera, ImagePointers(level.images),
                                    data.point_hosts, host_pixels);
    // The next level is made from this one's images, hosts included.
    if (l > 0) {
      for (size_t k = 0; k < scope.frames.size(); ++k) {
        if (!is_target[k]) local->levels[l - 1].images[k] = Image();
      }
    }
  }
  for (size_t k = 0; k < scope.frames.size(); ++k) {
    if (!is_target[k]) local->levels[num_levels - 1].images[k] = Image();
  }
  const std::vector<HostPatch>& full_patches = local->levels[0].patches;
  for (size_t k = 0; k < scope.points.size(); ++k) {
    if (!scope.point_is_owned[k]) continue;
    const HostPatch& patch = full_patches[k];
    local->owned_host_intensity.push_back(
        (patch.valid_mask >> kPatternCentre) & 1u
            ? patch.intensity_host[kPatternCentre]
            : 0.0f);
  }
}

// Moves `local` to pyramid level `level`, which may not be coarser than its
// current one, and frees the coarser levels.
void MoveToLevel(int level, LocalCluster* local) {
  if (level == local->level) return;
  if (level > local->level || level < 0) {
    throw std::invalid_argument(
        "cluster " + std::to_string(local->cluster) + ": pyramid level " +
        std::to_string(level) + " after level " + std::to_string(local->level) +
        " (levels go from coarse to fine, 0 the finest)");
  }
  ClusterLevel& target = local->levels[level];
  local->update->SetResolution(target.camera, ImagePointers(target.images),
                               std::move(target.patches));
  target.patches = std::vector<HostPatch>();
  local->levels.resize(level + 1);
  local->level = level;
}

std::unique_ptr<LocalCluster> BuildCluster(
    proto::ClusterSetup setup, std::vector<std::string> image_files) {
  CheckClusterSetup(setup);
  auto local = std::make_unique<LocalCluster>();
  local->cluster = setup.cluster();
  const int num_levels = setup.settings.pyramid_levels;
  BuildLevels(num_levels, setup, &image_files, local.get());
  // The solve starts on the coarsest level.
  local->level = num_levels - 1;
  ClusterLevel& coarsest = local->levels[local->level];
  setup.problem.data.camera = coarsest.camera;
  setup.problem.data.patches = std::move(coarsest.patches);
  coarsest.patches = std::vector<HostPatch>();
  std::vector<const Image*> images = ImagePointers(coarsest.images);
  local->update = std::make_unique<LocalUpdate>(
      std::move(setup.problem), std::move(images), setup.settings.photometric,
      setup.settings.local);
  return local;
}

proto::ClusterReply Iterate(LocalUpdate& update,
                            const proto::ClusterCommand& command) {
  proto::ClusterReply reply;
  reply.cluster = command.cluster;
  reply.global_cost_share =
      update.GlobalCostShare(command.globals, command.gauge).cost;
  const LocalUpdateResult result =
      update.Step(command.targets.empty() ? command.globals : command.targets,
                  command.gauge, command.rho);
  if (!result.summary.IsSolutionUsable()) {
    throw std::runtime_error(
        "cluster " + std::to_string(command.cluster) +
        ": local update failed: " + result.summary.message);
  }
  const PhotometricSolveSummary& summary = result.summary;
  // Empty only for a solve Ceres ends before its first iteration.
  const PhotometricIterationRecord last = summary.iterations.empty()
                                              ? PhotometricIterationRecord()
                                              : summary.iterations.back();
  spdlog::debug(
      "cluster {}: local update from lambda {:.3e}: {} of {} LM iterations "
      "successful, cost {:.6e} -> {:.6e} (penalties {:.3e} -> {:.3e}), "
      "last candidate {:.6e}, radius {:.3e} at the end: {}",
      command.cluster, result.initial_lambda, summary.num_successful_iterations,
      summary.num_iterations,
      summary.initial_photometric_cost + summary.initial_penalty_cost,
      summary.final_photometric_cost + summary.final_penalty_cost,
      summary.initial_penalty_cost, summary.final_penalty_cost,
      last.candidate_cost, last.trust_region_radius, summary.message);
  reply.consensus_frames = result.copies.local;
  LocalUpdate::OwnedFrames owned = update.GetOwnedFrames();
  reply.partition_frames = std::move(owned.frames);
  reply.partition_frame_values = std::move(owned.local);
  reply.local_cost = result.summary.final_photometric_cost;
  reply.num_iterations = result.summary.num_iterations;
  reply.num_successful_iterations = result.summary.num_successful_iterations;
  reply.min_successful_lambda = result.summary.min_successful_lambda;
  reply.cpu_seconds = result.cpu_seconds;
  reply.wall_seconds = result.wall_seconds;
  reply.preprocessor_seconds = result.summary.preprocessor_seconds;
  return reply;
}

// The owned points after the last gauge (d ← d / s̃, eq. 12).
proto::ClusterPoints FinalPointsOf(const LocalCluster& local,
                                   const proto::ClusterCommand& command) {
  LocalUpdate& update = *local.update;
  update.AdoptGlobals(command.globals, command.gauge);
  update.Refit();
  LocalUpdate::OwnedPoints owned = update.GetOwnedPoints();
  proto::ClusterPoints points;
  points.cluster = command.cluster;
  points.points = std::move(owned.points);
  points.inv_dist = std::move(owned.inv_dist);
  points.host_intensity = local.owned_host_intensity;
  LocalUpdate::OwnedFrames frames = update.GetOwnedFrames();
  points.partition_frames = std::move(frames.frames);
  points.partition_frame_values = std::move(frames.local);
  points.global_cost_share =
      update.GlobalCostShare(command.globals, Gauge::Identity()).cost;
  return points;
}

}  // namespace

void CheckClusterSetup(const proto::ClusterSetup& setup) {
  const ClusterScope& scope = setup.problem.scope;
  CheckClusterProblem(scope, setup.problem.data);
  const std::string where = "cluster " + std::to_string(scope.cluster) + ": ";
  if (setup.image_names.size() != scope.frames.size()) {
    throw std::invalid_argument(
        where + std::to_string(setup.image_names.size()) + " image names for " +
        std::to_string(scope.frames.size()) + " frames");
  }
  std::string why;
  if (!setup.settings.local.Check(&why) ||
      !setup.settings.photometric.Check(&why)) {
    throw std::invalid_argument(where + "the local update's settings: " + why);
  }
  const int num_levels = setup.settings.pyramid_levels;
  if (num_levels < 1) {
    throw std::invalid_argument(where + "pyramid_levels " +
                                std::to_string(num_levels) + " (>= 1)");
  }
  setup.problem.data.camera.AtLevel(num_levels - 1);  // throws when too small
}

LocalSolverTimes ServeLocalUpdates(proto::Communicator& comm, int num_clusters,
                                   bool restore) {
  comm.set_in_exchange(true);
  std::vector<std::unique_ptr<LocalCluster>> clusters;
  std::string error;
  for (int n = 0; n < num_clusters; ++n) {
    proto::ClusterSetup setup =
        comm.Recv<proto::ClusterSetup>(kMasterRank, proto::Tag::kClusterSetup);
    ReceiveObservations(comm, &setup);
    std::vector<std::string> image_files =
        ReceiveImageFiles(comm, setup.problem.scope);
    if (!error.empty()) continue;  // receive the rest, report the first error
    const int cluster = setup.cluster();
    try {
      clusters.push_back(
          BuildCluster(std::move(setup), std::move(image_files)));
      spdlog::debug("cluster {}: {} frames, {} points, {} residuals",
                    clusters.back()->cluster,
                    clusters.back()->update->scope().frames.size(),
                    clusters.back()->update->scope().points.size(),
                    clusters.back()->update->scope().observations.size());
    } catch (const std::exception& e) {
      error = "building the local problem of cluster " +
              std::to_string(cluster) + ": " + e.what();
    }
  }
  const auto find = [&](int cluster) -> LocalCluster& {
    for (const auto& local : clusters) {
      if (local->cluster == cluster) return *local;
    }
    throw std::invalid_argument("cluster " + std::to_string(cluster) +
                                " is not held by this worker");
  };
  if (restore) {
    const proto::ClusterStates states =
        comm.Recv<proto::ClusterStates>(kMasterRank, proto::Tag::kClusterState);
    if (error.empty()) {
      try {
        for (const proto::ClusterState& state : states.clusters) {
          LocalCluster& local = find(state.cluster);
          MoveToLevel(state.level, &local);
          local.update->Restore(
              {state.frames, state.inv_dist, state.initial_lambda});
        }
      } catch (const std::exception& e) {
        error = "restoring the checkpoint: " + std::string(e.what());
      }
    }
  }
  LocalSolverTimes times;
  for (const auto& local : clusters) {
    times.num_observations +=
        static_cast<int64_t>(local->update->scope().observations.size());
  }
  while (true) {
    const auto wait_start = std::chrono::steady_clock::now();
    const proto::IterationCommand command = comm.Recv<proto::IterationCommand>(
        kMasterRank, proto::Tag::kIterationCommand);
    times.wait_seconds += SecondsSince(wait_start);
    if (command.action == proto::IterationAction::kAbort) {
      comm.set_in_exchange(false);
      return times;
    }
    if (command.action == proto::IterationAction::kCheckpoint) {
      proto::ClusterStates states;
      if (error.empty()) {
        for (const auto& local : clusters) {
          LocalUpdate::SavedState saved = local->update->Save();
          states.clusters.push_back(
              {local->cluster, local->level, std::move(saved.frames),
               std::move(saved.inv_dist), saved.initial_lambda});
        }
      } else {
        states.error = error;
      }
      comm.Send(states, kMasterRank, proto::Tag::kClusterState);
      continue;
    }
    if (command.action == proto::IterationAction::kFinish) {
      proto::FinalPoints final_points;
      if (error.empty()) {
        try {
          for (const proto::ClusterCommand& cluster : command.clusters) {
            LocalCluster& local = find(cluster.cluster);
            MoveToLevel(command.level, &local);
            final_points.clusters.push_back(FinalPointsOf(local, cluster));
          }
        } catch (const std::exception& e) {
          error = e.what();
        }
      }
      if (!error.empty()) {
        final_points.clusters.clear();
        final_points.error = error;
      }
      comm.Send(final_points, kMasterRank, proto::Tag::kFinalPoints);
      comm.set_in_exchange(false);
      return times;
    }
    proto::IterationReply reply;
    if (error.empty()) {
      try {
        for (const proto::ClusterCommand& cluster : command.clusters) {
          LocalCluster& local = find(cluster.cluster);
          MoveToLevel(command.level, &local);
          reply.clusters.push_back(Iterate(*local.update, cluster));
          times.local_update_cpu_seconds += reply.clusters.back().cpu_seconds;
          times.local_update_wall_seconds += reply.clusters.back().wall_seconds;
        }
      } catch (const std::exception& e) {
        error = e.what();
      }
    }
    if (!error.empty()) {
      reply.clusters.clear();
      reply.error = error;
    }
    reply.peak_rss_bytes = PeakRssBytes();
    comm.Send(reply, kMasterRank, proto::Tag::kIterationReply);
  }
}

}  // namespace dpba
