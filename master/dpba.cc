#include "master/dpba.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "common/map/map_spill.h"
#include "common/photometric/map_problem.h"
#include "common/util/file_util.h"
#include "common/util/memory.h"
#include "common/util/options.h"
#include "common/util/signals.h"
#include "common/util/timer.h"
#include "master/worker_messages.h"

namespace dpba {
namespace {

using Clock = std::chrono::steady_clock;

// The local positions of the consensus frames of a scope (eq. 8 applies).
std::vector<int64_t> ConsensusFrames(const ClusterScope& scope) {
  std::vector<int64_t> frames;
  for (size_t k = 0; k < scope.frames.size(); ++k) {
    if (scope.frame_is_shared[k]) frames.push_back(scope.frames[k]);
  }
  return frames;
}

// Receives one message of type Message from every worker, in rank order,
// before anything is checked, so that no worker is left blocked in a send.
template <class Message>
std::vector<Message> ReceiveFromWorkers(proto::Communicator& comm,
                                        proto::Tag tag) {
  std::vector<Message> messages;
  for (int rank = 1; rank < comm.size(); ++rank) {
    messages.push_back(comm.Recv<Message>(rank, tag));
  }
  return messages;
}

void SendToWorkers(proto::Communicator& comm,
                   const std::vector<proto::IterationCommand>& commands) {
  for (int rank = 1; rank < comm.size(); ++rank) {
    comm.Send(commands[rank - 1], rank, proto::Tag::kIterationCommand);
  }
}

// What keeps `checkpoint` from continuing on this decomposition, "" when
// nothing: one state per frame, one gauge, multipliers and local state per
// cluster and consensus frame, one record per outer iteration run.
std::string ResumeMismatch(
    const DpbaCheckpoint& checkpoint, size_t num_frames,
    const std::vector<std::vector<int64_t>>& consensus_frames) {
  const size_t num_clusters = consensus_frames.size();
  if (checkpoint.clusters.size() != num_clusters ||
      checkpoint.gauges.size() != num_clusters ||
      checkpoint.duals.size() != num_clusters) {
    return "the checkpoint has " + std::to_string(checkpoint.clusters.size()) +
           " clusters, this run " + std::to_string(num_clusters) +
           " (with clustering.num_clusters 0 the clusters follow the number "
           "of workers: set it to the checkpoint's)";
  }
  if (checkpoint.state.size() != num_frames) {
    return "the checkpoint has " + std::to_string(checkpoint.state.size()) +
           " frames, the map " + std::to_string(num_frames);
  }
  if (checkpoint.next_iteration < 1 ||
      checkpoint.iterations.size() !=
          static_cast<size_t>(checkpoint.next_iteration)) {
    return "the checkpoint holds " +
           std::to_string(checkpoint.iterations.size()) +
           " records for outer iteration " +
           std::to_string(checkpoint.next_iteration);
  }
  for (size_t l = 0; l < num_clusters; ++l) {
    if (checkpoint.clusters[l].cluster != static_cast<int>(l) ||
        checkpoint.duals[l].size() != consensus_frames[l].size()) {
      return "cluster " + std::to_string(l) +
             " of the checkpoint does not fit this run's";
    }
  }
  return "";
}

// Ends the exchange on every worker (kAbort with `reason`): they are back
// in their control loop.
void EndExchange(proto::Communicator& comm, const std::string& reason) {
  proto::IterationCommand abort;
  abort.action = proto::IterationAction::kAbort;
  abort.reason = reason;
  SendToWorkers(comm,
                std::vector<proto::IterationCommand>(comm.size() - 1, abort));
  comm.set_in_exchange(false);
}

// EndExchange, then throws `error`.
[[noreturn]] void AbortExchange(proto::Communicator& comm,
                                const std::string& error) {
  EndExchange(comm, error);
  throw std::runtime_error(error);
}

// AbortExchange with the first worker error, naming the worker.
[[noreturn]] void AbortWorkers(proto::Communicator& comm, int rank,
                               const std::string& error) {
  AbortExchange(comm, "worker " + std::to_string(rank) + ": " + error);
}

}  // namespace

bool DpbaOptions::Check(std::string* why) const {
  return CheckField(max_outer_iterations >= 1, "max_outer_iterations", ">= 1",
                    max_outer_iterations, why) &&
         CheckField(
             std::isfinite(function_tolerance) && function_tolerance >= 0.0,
             "function_tolerance", ">= 0", function_tolerance, why) &&
         CheckField(tolerance_window >= 1, "tolerance_window", ">= 1",
                    tolerance_window, why) &&
         CheckField(coarse_outer_iterations >= 1, "coarse_outer_iterations",
                    ">= 1", coarse_outer_iterations, why) &&
         CheckField(checkpoint_every >= 0, "checkpoint_every", ">= 0",
                    checkpoint_every, why) &&
         consensus.Check(why) && local.Check(why);
}

DpbaResult RunDpba(const DpbaOptions& options,
                   const PhotometricOptions& photometric_options,
                   PhotometricProblemData data, Decomposition decomposition,
                   int pyramid_levels, Map* map, proto::Communicator& comm,
                   const DpbaIterationCallback& on_iteration,
                   const DpbaCheckpoint* resume,
                   const DpbaCheckpointCallback& on_checkpoint,
                   SpilledMapStructure* spilled) {
  std::string why;
  if (!options.Check(&why)) throw std::invalid_argument("DpbaOptions: " + why);
  if (pyramid_levels < 1) {
    throw std::invalid_argument("dpba: pyramid levels " +
                                std::to_string(pyramid_levels) + " (>= 1)");
  }
  map->camera.AtLevel(pyramid_levels - 1);  // throws when the camera is small
  const int num_workers = comm.size() - 1;
  if (num_workers < 1) throw std::invalid_argument("dpba needs workers");
  const auto start = Clock::now();
  map->RebuildIndex();

  const int num_clusters = static_cast<int>(decomposition.clusters.size());
  if (decomposition.copies_of_frame.size() != data.frames.size() ||
      data.frames.size() != map->frames.size()) {
    throw std::invalid_argument(
        "dpba: the decomposition has " +
        std::to_string(decomposition.copies_of_frame.size()) +
        " frames, the problem " + std::to_string(data.frames.size()) +
        ", the map " + std::to_string(map->frames.size()));
  }
  DpbaResult result;
  result.num_clusters = num_clusters;
  result.kappa = ConsensusKappa(decomposition);
  const auto rank_of = [num_workers](int l) { return 1 + l % num_workers; };

  // Setup: each worker gets only its clusters and the images they read.
  std::vector<std::vector<int>> clusters_of_worker(num_workers);
  for (int l = 0; l < num_clusters; ++l) {
    clusters_of_worker[rank_of(l) - 1].push_back(l);
  }
  // An image file that is gone is found before the exchange starts, where
  // the run can still fail cleanly.
  for (const Frame& frame : map->frames) {
    const std::string path = map->directory + "/" + frame.image;
    if (!IsRegularFile(path)) {
      ThrowInputError(
          path, 0, "",
          "image of frame " + std::to_string(frame.id) + " does not exist");
    }
  }
  std::vector<std::vector<int64_t>> consensus_frames(num_clusters);
  for (int l = 0; l < num_clusters; ++l) {
    consensus_frames[l] = ConsensusFrames(decomposition.clusters[l]);
  }
  if (resume) {
    const std::string mismatch =
        ResumeMismatch(*resume, data.frames.size(), consensus_frames);
    if (!mismatch.empty()) {
      throw std::invalid_argument("dpba: cannot resume: " + mismatch);
    }
  }
  for (int rank = 1; rank <= num_workers; ++rank) {
    proto::ControlMessage solve;
    solve.command = proto::Command::kSolve;
    solve.num_clusters =
        static_cast<int32_t>(clusters_of_worker[rank - 1].size());
    solve.restore = resume != nullptr;
    comm.Send(solve, rank, proto::Tag::kControl);
  }
  comm.set_in_exchange(true);
  proto::LocalSolveSettings settings;
  settings.local = options.local;
  settings.photometric = photometric_options;
  settings.pyramid_levels = pyramid_levels;
  std::vector<size_t> owned_points(num_clusters, 0);  // per cluster
  for (int l = 0; l < num_clusters; ++l) {
    proto::ClusterSetup setup;
    setup.problem =
        TakeClusterProblemWithoutObservations(data, &decomposition, l);
    const ClusterScope& scope = setup.problem.scope;
    owned_points[l] = static_cast<size_t>(std::count(
        scope.point_is_owned.begin(), scope.point_is_owned.end(), true));
    setup.image_names.resize(scope.frames.size());
    for (size_t k = 0; k < scope.frames.size(); ++k) {
      if (scope.frame_needs_image[k]) {
        setup.image_names[k] = map->frames[scope.frames[k]].image;
      }
    }
    setup.settings = settings;
    // The scope's per-observation lists travel in the chunks: they are set
    // aside while the setup is encoded and sent, then the chunks are made
    // from them.
    std::vector<int64_t> indices;
    std::vector<double> weights;
    const auto swap_lists = [&] {
      indices.swap(setup.problem.scope.observations);
      weights.swap(setup.problem.scope.weights);
    };
    swap_lists();
    const size_t num_observations = indices.size();
    setup.num_observations = static_cast<int64_t>(num_observations);
    comm.Send(setup, rank_of(l), proto::Tag::kClusterSetup);
    swap_lists();  // back into the scope
    const size_t chunk_size = proto::kObservationsPerChunk;
    for (size_t first = 0; first < num_observations; first += chunk_size) {
      const size_t end = std::min(num_observations, first + chunk_size);
      proto::ObservationChunk chunk;
      chunk.cluster = l;
      chunk.first = static_cast<int64_t>(first);
      chunk.observations = ClusterObservations(data, scope, first, end);
      chunk.indices.assign(scope.observations.begin() + first,
                           scope.observations.begin() + end);
      chunk.weights.assign(scope.weights.begin() + first,
                           scope.weights.begin() + end);
      comm.Send(chunk, rank_of(l), proto::Tag::kObservationChunk);
    }
    for (size_t k = 0; k < scope.frames.size(); ++k) {
      if (!scope.frame_needs_image[k]) continue;
      proto::ImageFile image;
      image.cluster = l;
      image.frame = static_cast<int64_t>(k);
      image.bytes = ReadFileBytes(map->directory + "/" + setup.image_names[k]);
      comm.Send(image, rank_of(l), proto::Tag::kImageFile);
    }
  }
  if (resume) {
    std::vector<proto::ClusterStates> states(num_workers);
    for (const proto::ClusterState& state : resume->clusters) {
      states[rank_of(state.cluster) - 1].clusters.push_back(state);
    }
    for (int rank = 1; rank <= num_workers; ++rank) {
      comm.Send(states[rank - 1], rank, proto::Tag::kClusterState);
    }
  }
  spdlog::info("dpba: {} clusters on {} workers sent in {:.2f} s, kappa {:.3f}",
               num_clusters, num_workers, SecondsSince(start), result.kappa);
  result.peak_rss.push_back({"setup", PeakRssSinceResetBytes()});

  // The global state of every frame; consensus frames are overwritten by
  // the global update, single-copy frames by their cluster's local value.
  // Of the problem and its decomposition only the copies of each frame are
  // kept from here on; the outer loop's peak is measured from there.
  std::vector<FrameParameters> state = std::move(data.frames);
  data = PhotometricProblemData();
  const std::vector<int> copies_of_frame =
      std::move(decomposition.copies_of_frame);
  decomposition = Decomposition();
  ReleaseFreedMemory();
  ResetPeakRss();
  std::vector<Gauge> gauges(num_clusters, Gauge::Identity());
  // u_i^l per cluster and consensus frame, with consensus.multipliers.
  std::vector<std::vector<CopyDual>> duals(num_clusters);
  for (int l = 0; l < num_clusters; ++l) {
    duals[l].resize(consensus_frames[l].size());
  }
  const auto solve_start = Clock::now();
  // The coarse-to-fine schedule: `level` is that of the next outer
  // iteration's updates; a coarse level ends after coarse_outer_iterations
  // or when its cost converges, the full level after max_outer_iterations
  // or when its cost converges.
  int level = pyramid_levels - 1;
  int iterations_at_level = 0;
  bool level_converged = false;
  // The global costs at the current level so far, from the one it started
  // at (function_tolerance compares costs at one level only).
  std::vector<double> level_costs;
  int first_iteration = 0;
  double time_offset = 0.0;  // the solve time before a resume
  if (resume) {
    state = resume->state;
    gauges = resume->gauges;
    duals = resume->duals;
    level = resume->level;
    iterations_at_level = resume->iterations_at_level;
    level_converged = resume->level_converged;
    level_costs = resume->level_costs;
    first_iteration = resume->next_iteration;
    result.initial_global_cost = resume->initial_global_cost;
    result.num_scale_fallbacks = resume->num_scale_fallbacks;
    result.iterations = resume->iterations;
    time_offset = result.iterations.back().time_seconds;
    for (size_t i = 0; i < state.size(); ++i) {
      SetFrameState(state[i], &map->frames[i]);
    }
    // The completed records again; the last one completes below.
    if (on_iteration) {
      for (size_t n = 0; n + 1 < result.iterations.size(); ++n) {
        on_iteration(&result.iterations[n], *map);
      }
    }
    spdlog::info("dpba: resumed at outer iteration {}", first_iteration + 1);
  }
  const int planned_iterations =
      options.max_outer_iterations +
      (pyramid_levels - 1) * options.coarse_outer_iterations;
  // The cluster commands of the current globals and gauges.
  const auto cluster_commands = [&](const PenaltyWeights& rho) {
    std::vector<proto::IterationCommand> commands(num_workers);
    for (proto::IterationCommand& command : commands) command.level = level;
    for (int l = 0; l < num_clusters; ++l) {
      proto::ClusterCommand command;
      command.cluster = l;
      for (size_t k = 0; k < consensus_frames[l].size(); ++k) {
        const FrameParameters& global = state[consensus_frames[l][k]];
        command.globals.push_back(global);
        if (options.consensus.multipliers) {
          command.targets.push_back(ShiftedTarget(global, duals[l][k]));
        }
      }
      command.gauge = gauges[l];
      command.rho = rho;
      commands[rank_of(l) - 1].clusters.push_back(std::move(command));
    }
    return commands;
  };
  // The workers evaluate the global cost (eq. 1) at the globals they are
  // sent, at the command's level, so the cost of iteration k's result
  // arrives with iteration k+1's replies (or the final points); its record
  // is completed then. Costs are compared only at one level.
  const auto complete_record = [&](double global_cost, int cost_level) {
    DpbaIterationRecord& record = result.iterations.back();
    record.global_cost = global_cost;
    result.final_global_cost = global_cost;
    const double previous_time = result.iterations.size() > 1
                                     ? result.iterations.end()[-2].time_seconds
                                     : 0.0;
    if (on_iteration) on_iteration(&record, *map);
    spdlog::info(
        "dpba outer {}/{}{}: global cost {:.6e}, local cost {:.6e}, "
        "rho_R {:.3e}{}, {:.2f} s, at most {:.0f} s left",
        record.iteration, planned_iterations,
        pyramid_levels > 1 ? fmt::format(" (level {})", record.level) : "",
        record.global_cost, record.local_cost, record.rho_rotation,
        record.ate_rmse ? fmt::format(", ATE {:.6f} m", *record.ate_rmse) : "",
        record.time_seconds - previous_time,
        record.time_seconds / record.iteration *
            (planned_iterations - record.iteration));
    if (cost_level != record.level) {  // the start of a finer level
      level_costs.assign(1, global_cost);
      return;
    }
    level_costs.push_back(global_cost);
    const int window = options.tolerance_window;
    if (options.function_tolerance <= 0.0 ||
        static_cast<int>(level_costs.size()) <= window) {
      return;
    }
    const double before = level_costs.end()[-1 - window];
    if (before - global_cost < options.function_tolerance * window * before) {
      spdlog::info(
          "dpba: global cost fell by less than {} relative per outer "
          "iteration over the last {}{}",
          options.function_tolerance, window,
          record.level > 0 ? fmt::format(" on pyramid level {}", record.level)
                           : "");
      level_converged = record.level == level;
    }
  };
  for (int k = first_iteration;; ++k) {
    const int level_iterations = level > 0 ? options.coarse_outer_iterations
                                           : options.max_outer_iterations;
    if (level_converged || iterations_at_level == level_iterations) {
      if (level == 0) break;
      --level;
      iterations_at_level = 0;
      level_converged = false;
      spdlog::info("dpba: pyramid level {} from outer iteration {}", level,
                   k + 1);
    }
    ++iterations_at_level;
    const PenaltyWeights rho =
        ConsensusPenaltyWeights(options.consensus, result.kappa, k);
    SendToWorkers(comm, cluster_commands(rho));
    const std::vector<proto::IterationReply> replies =
        ReceiveFromWorkers<proto::IterationReply>(comm,
                                                  proto::Tag::kIterationReply);
    DpbaIterationRecord record;
    record.iteration = k + 1;
    record.level = level;
    record.rho_rotation = rho.rotation;
    double global_cost = 0.0;
    std::vector<ClusterCopies> copies(num_clusters);
    std::vector<const proto::ClusterReply*> reply_of(num_clusters, nullptr);
    for (size_t w = 0; w < replies.size(); ++w) {
      const int rank = static_cast<int>(w) + 1;
      if (!replies[w].error.empty()) {
        AbortWorkers(comm, rank, replies[w].error);
      }
      const std::string mismatch =
          ReplyMismatch(replies[w], clusters_of_worker[w], consensus_frames,
                        static_cast<int64_t>(state.size()));
      if (!mismatch.empty()) AbortWorkers(comm, rank, mismatch);
      double cpu_seconds = 0.0;
      for (const proto::ClusterReply& reply : replies[w].clusters) {
        reply_of[reply.cluster] = &reply;
        cpu_seconds += reply.cpu_seconds;
        record.local_iterations += reply.num_iterations;
        record.successful_local_steps += reply.num_successful_iterations;
        record.clusters_without_step +=
            reply.num_successful_iterations == 0 ? 1 : 0;
        record.local_wall_seconds += reply.wall_seconds;
        record.preprocessor_seconds += reply.preprocessor_seconds;
        copies[reply.cluster] = {
            consensus_frames[reply.cluster], reply.consensus_frames, {}};
        if (options.consensus.multipliers) {
          copies[reply.cluster].duals = duals[reply.cluster];
        }
      }
      record.slowest_local_cpu_seconds =
          std::max(record.slowest_local_cpu_seconds, cpu_seconds);
    }
    // Summed in cluster order, whichever worker holds a cluster.
    for (const proto::ClusterReply* reply : reply_of) {
      global_cost += reply->global_cost_share;
      record.local_cost += reply->local_cost;
    }
    if (k == 0) {
      result.initial_global_cost = global_cost;
      level_costs.assign(1, global_cost);
    } else {
      complete_record(global_cost, level);
    }
    const auto consensus_start = Clock::now();
    const ConsensusResult consensus = RunConsensus(
        options.consensus, copies, static_cast<int64_t>(state.size()));
    for (int l = 0; l < num_clusters; ++l) {
      for (int64_t i : consensus_frames[l]) state[i] = consensus.globals[i];
      const proto::ClusterReply& reply = *reply_of[l];
      for (size_t n = 0; n < reply.partition_frames.size(); ++n) {
        const int64_t i = reply.partition_frames[n];
        if (copies_of_frame[i] < 2) {
          state[i] =
              ApplyGauge(consensus.gauges[l], reply.partition_frame_values[n]);
        }
      }
    }
    for (int l = 0; l < num_clusters; ++l) {
      const Gauge& gauge = consensus.gauges[l];
      const bool gauge_finite =
          gauge.R_tilde.allFinite() && gauge.t_tilde.allFinite() &&
          std::isfinite(gauge.s_tilde) && std::isfinite(gauge.a_tilde);
      for (int64_t i : consensus_frames[l]) {
        if (!gauge_finite || !IsFinite(state[i])) {
          AbortExchange(comm, "the consensus: cluster " + std::to_string(l) +
                                  ": frame " + std::to_string(i) +
                                  " or the gauge is not finite");
        }
      }
    }
    gauges = consensus.gauges;
    record.consensus_residual =
        ComputeConsensusResidual(copies, gauges, consensus.globals);
    if (options.consensus.multipliers) {
      // ρ grows by β before the next local update: the scaled duals shrink
      // by as much, so the multipliers ρ u carry over.
      const double scale = 1.0 / options.consensus.beta;
      for (int l = 0; l < num_clusters; ++l) {
        UpdateDuals(gauges[l], state, scale, &copies[l]);
        duals[l] = std::move(copies[l].duals);
      }
    }
    record.consensus_seconds = SecondsSince(consensus_start);
    record.num_scale_fallbacks = consensus.num_scale_fallbacks;
    record.time_seconds = time_offset + SecondsSince(solve_start);
    result.num_scale_fallbacks += consensus.num_scale_fallbacks;
    result.num_degenerate_clusters = consensus.num_degenerate_clusters;
    result.final_local_cost = record.local_cost;
    result.iterations.push_back(record);
    for (size_t i = 0; i < state.size(); ++i) {
      SetFrameState(state[i], &map->frames[i]);
    }
    const bool stop = on_checkpoint && TakeCheckpointRequest();
    if (stop || (on_checkpoint && options.checkpoint_every > 0 &&
                 (k + 1) % options.checkpoint_every == 0)) {
      const auto checkpoint_start = Clock::now();
      proto::IterationCommand command;
      command.action = proto::IterationAction::kCheckpoint;
      SendToWorkers(comm,
                    std::vector<proto::IterationCommand>(num_workers, command));
      std::vector<proto::ClusterStates> states =
          ReceiveFromWorkers<proto::ClusterStates>(comm,
                                                   proto::Tag::kClusterState);
      DpbaCheckpoint checkpoint;
      checkpoint.clusters.resize(num_clusters);
      for (size_t w = 0; w < states.size(); ++w) {
        const int rank = static_cast<int>(w) + 1;
        if (!states[w].error.empty()) {
          AbortWorkers(comm, rank, states[w].error);
        }
        const std::string mismatch = ClusterSetMismatch(
            states[w].clusters, clusters_of_worker[w], "the checkpoint");
        if (!mismatch.empty()) AbortWorkers(comm, rank, mismatch);
        for (proto::ClusterState& cluster : states[w].clusters) {
          checkpoint.clusters[cluster.cluster] = std::move(cluster);
        }
      }
      checkpoint.next_iteration = k + 1;
      checkpoint.level = level;
      checkpoint.iterations_at_level = iterations_at_level;
      checkpoint.level_converged = level_converged;
      checkpoint.level_costs = level_costs;
      checkpoint.initial_global_cost = result.initial_global_cost;
      checkpoint.num_scale_fallbacks = result.num_scale_fallbacks;
      checkpoint.state = state;
      checkpoint.gauges = gauges;
      checkpoint.duals = duals;
      checkpoint.iterations = result.iterations;
      on_checkpoint(checkpoint);
      spdlog::info("dpba: checkpoint after outer iteration {} in {:.2f} s",
                   k + 1, SecondsSince(checkpoint_start));
    }
    if (stop) {
      EndExchange(comm, "stopped after a checkpoint");
      throw DpbaStopped(k + 1);
    }
  }

  result.peak_rss.push_back({"outer_loop", PeakRssSinceResetBytes()});
  ResetPeakRss();
  if (spilled) spilled->Restore();
  // Finish: the global cost at the final globals and the owned points after
  // the last gauge (eq. 12).
  level = 0;
  std::vector<proto::IterationCommand> finish = cluster_commands({});
  for (proto::IterationCommand& command : finish) {
    command.action = proto::IterationAction::kFinish;
  }
  SendToWorkers(comm, finish);
  const std::vector<proto::FinalPoints> points =
      ReceiveFromWorkers<proto::FinalPoints>(comm, proto::Tag::kFinalPoints);
  comm.set_in_exchange(false);
  result.host_intensity.assign(map->points.size(), 0.0);
  std::vector<double> final_cost_shares(num_clusters, 0.0);
  for (size_t w = 0; w < points.size(); ++w) {
    if (!points[w].error.empty()) {
      throw std::runtime_error("worker " + std::to_string(w + 1) + ": " +
                               points[w].error);
    }
    const std::string mismatch =
        FinalPointsMismatch(points[w], clusters_of_worker[w], owned_points,
                            static_cast<int64_t>(map->points.size()),
                            static_cast<int64_t>(state.size()));
    if (!mismatch.empty()) {
      throw std::runtime_error("worker " + std::to_string(w + 1) + ": " +
                               mismatch);
    }
    for (const proto::ClusterPoints& cluster : points[w].clusters) {
      final_cost_shares[cluster.cluster] = cluster.global_cost_share;
      for (size_t n = 0; n < cluster.points.size(); ++n) {
        const auto q = static_cast<size_t>(cluster.points[n]);
        map->points[q].inv_dist_host = cluster.inv_dist[n];
        result.host_intensity[q] = cluster.host_intensity[n];
      }
      // The refit single-copy frames, already in the globals' gauge.
      for (size_t n = 0; n < cluster.partition_frames.size(); ++n) {
        const int64_t i = cluster.partition_frames[n];
        if (copies_of_frame[i] < 2) {
          SetFrameState(cluster.partition_frame_values[n], &map->frames[i]);
        }
      }
    }
  }
  double final_global_cost = 0.0;  // in cluster order, as above
  for (double share : final_cost_shares) final_global_cost += share;
  complete_record(final_global_cost, 0);
  result.peak_rss.push_back({"finish", PeakRssSinceResetBytes()});
  return result;
}

}  // namespace dpba
