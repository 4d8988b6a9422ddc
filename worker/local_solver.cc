#include "worker/local_solver.h"

#include <deque>
#include <memory>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>
#include <opencv2/imgcodecs.hpp>

#include "common/geometry/image.h"
#include "common/partition/consensus.h"
#include "common/partition/local_update.h"
#include "common/util/memory.h"

namespace dpba {
namespace {

constexpr int kMasterRank = 0;

// One cluster's local problem and the images it reads.
struct LocalCluster {
  int cluster = 0;
  std::deque<Image> images;  // stable addresses for the problem
  std::unique_ptr<LocalUpdate> update;
};

std::unique_ptr<LocalCluster> BuildCluster(proto::ClusterSetup setup) {
  auto local = std::make_unique<LocalCluster>();
  local->cluster = setup.cluster();
  const ClusterScope& scope = setup.problem.scope;
  if (setup.image_files.size() != scope.frames.size()) {
    throw std::invalid_argument(
        "cluster " + std::to_string(local->cluster) + ": " +
        std::to_string(setup.image_files.size()) + " images for " +
        std::to_string(scope.frames.size()) + " frames");
  }
  std::vector<const Image*> images(scope.frames.size(), nullptr);
  for (size_t k = 0; k < scope.frames.size(); ++k) {
    const std::string& bytes = setup.image_files[k];
    if (bytes.empty()) continue;
    const cv::Mat encoded(1, static_cast<int>(bytes.size()), CV_8U,
                          const_cast<char*>(bytes.data()));
    const cv::Mat decoded = cv::imdecode(encoded, cv::IMREAD_UNCHANGED);
    if (decoded.empty()) {
      throw std::invalid_argument("cluster " + std::to_string(local->cluster) +
                                  ": the image of frame " +
                                  std::to_string(scope.frames[k]) +
                                  " does not decode");
    }
    images[k] = &local->images.emplace_back(decoded);
  }
  PhotometricOptions photometric;
  photometric.huber_gamma = setup.settings.huber_gamma;
  photometric.target_margin_px = setup.settings.target_margin_px;
  LocalUpdateOptions options;
  options.max_iterations = setup.settings.max_iterations;
  options.max_successful_iterations = setup.settings.max_successful_iterations;
  options.num_threads = setup.settings.num_threads;
  options.min_inv_dist = setup.settings.min_inv_dist;
  options.max_initial_lambda = setup.settings.max_initial_lambda;
  if (!FromString(setup.settings.linear_solver, &options.linear_solver) ||
      !FromString(setup.settings.sparse_library, &options.sparse_library) ||
      !FromString(setup.settings.jacobians, &photometric.jacobians)) {
    throw std::invalid_argument(
        "unknown linear solver '" + setup.settings.linear_solver +
        "', sparse library '" + setup.settings.sparse_library +
        "' or Jacobians '" + setup.settings.jacobians + "'");
  }
  local->update = std::make_unique<LocalUpdate>(
      std::move(setup.problem), std::move(images), photometric, options);
  return local;
}

// Eq. (1) over the cluster's own residuals at the globals of `command`: the
// consensus frames' globals, the other frames' local values after the gauge.
double GlobalCostShare(const LocalUpdate& update,
                       const proto::ClusterCommand& command) {
  const ClusterScope& scope = update.scope();
  const std::vector<FrameParameters>& local = update.problem().frames();
  std::vector<FrameParameters> globals(local.size());
  size_t next = 0;
  for (size_t k = 0; k < local.size(); ++k) {
    globals[k] = scope.frame_is_shared[k] ? command.globals.at(next++)
                                          : ApplyGauge(command.gauge, local[k]);
  }
  return update.GlobalCostShare(globals).cost;
}

proto::ClusterReply Iterate(LocalUpdate& update,
                            const proto::ClusterCommand& command) {
  proto::ClusterReply reply;
  reply.cluster = command.cluster;
  reply.global_cost_share = GlobalCostShare(update, command);
  const LocalUpdateResult result =
      update.Step(command.globals, command.gauge, command.rho);
  if (!result.summary.IsSolutionUsable()) {
    throw std::runtime_error(
        "cluster " + std::to_string(command.cluster) +
        ": local update failed: " + result.summary.message);
  }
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
  return reply;
}

// The owned points after the last gauge (d ← d / s̃, eq. 12).
proto::ClusterPoints FinalPointsOf(const LocalUpdate& update,
                                   const proto::ClusterCommand& command) {
  LocalUpdate::OwnedPoints owned = update.GetOwnedPoints();
  proto::ClusterPoints points;
  points.cluster = command.cluster;
  points.points = std::move(owned.points);
  points.inv_dist = std::move(owned.inv_dist);
  for (double& d : points.inv_dist) d /= command.gauge.s_tilde;
  return points;
}

}  // namespace

void ServeLocalUpdates(proto::Communicator& comm, int num_clusters) {
  std::vector<std::unique_ptr<LocalCluster>> clusters;
  std::string error;
  for (int n = 0; n < num_clusters; ++n) {
    proto::ClusterSetup setup =
        comm.Recv<proto::ClusterSetup>(kMasterRank, proto::Tag::kClusterSetup);
    if (!error.empty()) continue;  // receive the rest, report the first error
    try {
      clusters.push_back(BuildCluster(std::move(setup)));
      spdlog::debug("cluster {}: {} frames, {} points, {} residuals",
                    clusters.back()->cluster,
                    clusters.back()->update->scope().frames.size(),
                    clusters.back()->update->scope().points.size(),
                    clusters.back()->update->scope().observations.size());
    } catch (const std::exception& e) {
      error = e.what();
    }
  }
  const auto find = [&](int cluster) -> LocalUpdate& {
    for (const auto& local : clusters) {
      if (local->cluster == cluster) return *local->update;
    }
    throw std::invalid_argument("cluster " + std::to_string(cluster) +
                                " is not held by this worker");
  };
  while (true) {
    const proto::IterationCommand command = comm.Recv<proto::IterationCommand>(
        kMasterRank, proto::Tag::kIterationCommand);
    if (command.action == proto::IterationAction::kAbort) return;
    if (command.action == proto::IterationAction::kFinish) {
      proto::FinalPoints final_points;
      if (error.empty()) {
        try {
          for (const proto::ClusterCommand& cluster : command.clusters) {
            final_points.clusters.push_back(
                FinalPointsOf(find(cluster.cluster), cluster));
          }
        } catch (const std::exception& e) {
          error = e.what();
        }
      }
      if (!error.empty()) {
        final_points.clusters.assign(1, proto::ClusterPoints{});
        final_points.error = error;
      }
      comm.Send(final_points, kMasterRank, proto::Tag::kFinalPoints);
      return;
    }
    proto::IterationReply reply;
    if (error.empty()) {
      try {
        for (const proto::ClusterCommand& cluster : command.clusters) {
          reply.clusters.push_back(Iterate(find(cluster.cluster), cluster));
        }
      } catch (const std::exception& e) {
        error = e.what();
      }
    }
    if (!error.empty()) {
      reply.clusters.assign(1, proto::ClusterReply{});
      reply.clusters[0].error = error;
    }
    reply.peak_rss_bytes = PeakRssBytes();
    comm.Send(reply, kMasterRank, proto::Tag::kIterationReply);
  }
}

}  // namespace dpba
